# Calibration, import and camera capture (capture/); the lead's shot-format tests are in capture.cmake.
stickbend_add_test(capture_calibration_tests SOURCES capture_calibration_test.cpp
  LIBS stickbend_capture opencv_imgcodecs LABELS cpu)
stickbend_add_test(capture_import_tests SOURCES capture_import_test.cpp
  LIBS stickbend_capture opencv_imgcodecs opencv_videoio LABELS cpu)
