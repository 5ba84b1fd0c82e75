# The stickbend program as a user runs it.
stickbend_add_test(app_cli_tests SOURCES app_cli_test.cpp LIBS stickbend_capture LABELS cpu TIMEOUT 45)  # 12 s alone at most
target_compile_definitions(app_cli_tests PRIVATE STICKBEND_EXE="$<TARGET_FILE:stickbend>")
add_dependencies(app_cli_tests stickbend)
# Many shots: batch through GNU parallel, summary, the Slurm array task.
stickbend_add_test(app_batch_tests SOURCES app_batch_test.cpp LIBS stickbend_synth opencv_imgcodecs nlohmann_json::nlohmann_json
  LABELS cpu TIMEOUT 110)  # about 35 s alone on 2 cores
target_compile_definitions(app_batch_tests PRIVATE STICKBEND_EXE="$<TARGET_FILE:stickbend>"
  STICKBEND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(app_batch_tests stickbend)
# The coach's loop: live --replay headless, killed and resumed, bad input.
stickbend_add_test(app_live_tests SOURCES app_live_test.cpp LIBS stickbend_capture stickbend_synth opencv_imgcodecs
  nlohmann_json::nlohmann_json util LABELS cpu TIMEOUT 120)
target_compile_definitions(app_live_tests PRIVATE STICKBEND_EXE="$<TARGET_FILE:stickbend>")
add_dependencies(app_live_tests stickbend)
