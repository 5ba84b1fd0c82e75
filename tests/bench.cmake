# `stickbend bench` and `stickbend compare` as a user runs them, on a tiny synthetic shot (GPU:
# both backends on lavapipe).
stickbend_add_test(bench_tests SOURCES bench_test.cpp LIBS nlohmann_json::nlohmann_json LABELS gpu)
target_compile_definitions(bench_tests PRIVATE STICKBEND_EXE="$<TARGET_FILE:stickbend>")
add_dependencies(bench_tests stickbend)
