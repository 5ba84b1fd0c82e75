# The stickbend program as a user runs it.
stickbend_add_test(app_cli_tests SOURCES app_cli_test.cpp LIBS stickbend_capture LABELS cpu TIMEOUT 45)  # 12 s alone at most
target_compile_definitions(app_cli_tests PRIVATE STICKBEND_EXE="$<TARGET_FILE:stickbend>")
add_dependencies(app_cli_tests stickbend)
