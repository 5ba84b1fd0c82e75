stickbend_add_test(shot_format_tests SOURCES capture_shot_test.cpp LIBS stickbend_capture opencv_imgcodecs LABELS cpu capture)
# The armed loop of live: the pre-trigger ring, motion and requested triggers, the early peak.
stickbend_add_test(shot_trigger_tests SOURCES capture_shot_trigger_test.cpp LIBS stickbend_capture stickbend_analysis
  opencv_imgproc LABELS cpu capture)
