# `stickbend bench` and `stickbend compare` as a user runs them, on a tiny synthetic shot (GPU:
# both backends on lavapipe).
# Seconds alone on the 2-core machine: bench 16, compare 20, demo 30.
stickbend_add_test(bench_tests SOURCES bench_test.cpp LIBS nlohmann_json::nlohmann_json LABELS gpu
  SLOW Bench.WritesTheDocumentedJsonWithMeasuredTimes 100
       Compare.ExitStatusAgreesWithItsTable 120
       Demo.BothBackendsAreEvaluatedAndCompared 120)
target_compile_definitions(bench_tests PRIVATE STICKBEND_EXE="$<TARGET_FILE:stickbend>")
target_include_directories(bench_tests PRIVATE ${PROJECT_SOURCE_DIR})  # pipeline/parity.h, the table compare reads
add_dependencies(bench_tests stickbend)
