# The whole per-frame pipeline (pipeline/) on a small synthetic shot: accuracy against the truth
# on the CPU backend, the GPU backend against it, resume, and bad input.
stickbend_add_test(pipeline_tests
  SOURCES pipeline_process_test.cpp
  LIBS stickbend_pipeline stickbend_synth stickbend_analysis opencv_imgcodecs
  LABELS gpu pipeline
  TIMEOUT 45  # damaged frames 10 s alone
  # 33, 30, 22 and 44 s alone (the last: the GPU bend solver on lavapipe)
  SLOW Process.CpuBackendMatchesTheTruth 120
       ProcessGpu.SameAnglesAsTheCpuBackend 120
       ProcessGpu.GpuStereoFollowsTheTruth 120
       ProcessGpu.GpuBendSolverFollowsTheTruth 120
       Process.ResumeContinuesWhereTheRunStopped 90)
stickbend_add_test(pipeline_shaft_curve_tests
  SOURCES pipeline_shaft_curve_test.cpp
  LIBS stickbend_pipeline
  LABELS cpu pipeline)
stickbend_add_test(pipeline_track_tests
  SOURCES pipeline_track_test.cpp
  LIBS stickbend_pipeline
  LABELS cpu pipeline)
stickbend_add_test(pipeline_bend_search_tests
  SOURCES pipeline_bend_search_test.cpp
  LIBS stickbend_pipeline stickbend_synth stickbend_analysis stickbend_shaders
  LABELS gpu pipeline)
stickbend_add_test(pipeline_quality_tests
  SOURCES pipeline_quality_test.cpp
  LIBS stickbend_pipeline stickbend_synth
  LABELS cpu pipeline)
stickbend_add_test(pipeline_shaft_offsets_tests
  SOURCES pipeline_shaft_offsets_test.cpp
  LIBS stickbend_pipeline stickbend_synth
  LABELS gpu pipeline)
