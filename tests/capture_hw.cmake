# Calibration, import and camera capture (capture/); the lead's shot-format tests are in capture.cmake.
stickbend_add_test(capture_calibration_tests SOURCES capture_calibration_test.cpp
  LIBS stickbend_capture opencv_imgcodecs LABELS cpu capture TIMEOUT 45)  # the real pairs: 6 s alone
stickbend_add_test(capture_import_tests SOURCES capture_import_test.cpp
  LIBS stickbend_capture opencv_imgcodecs opencv_videoio LABELS cpu capture)
stickbend_add_test(capture_acquisition_tests SOURCES capture_acquisition_test.cpp
  LIBS stickbend_capture LABELS cpu capture)
stickbend_add_test(capture_aravis_tests SOURCES capture_aravis_test.cpp
  LIBS stickbend_capture LABELS cpu capture
  SLOW FakeGvCameras.CameraThatStopsMidCaptureKeepsWhatWasCaptured 60  # 17 s alone
       FakeGvCameras.LiveShotOfAStickIsTriggeredByMotionAndProcessedEndToEnd 90)  # 27 s alone
# Two fake GigE Vision cameras that show a shot's images, for live end to end.
add_executable(fake_stick_cameras support/fake_stick_cameras.cpp)
target_link_libraries(fake_stick_cameras PRIVATE stickbend_capture PkgConfig::ARAVIS stickbend_warnings)
target_compile_definitions(capture_aravis_tests PRIVATE STICKBEND_EXE="$<TARGET_FILE:stickbend>"
  FAKE_STICK_CAMERAS_EXE="$<TARGET_FILE:fake_stick_cameras>")
add_dependencies(capture_aravis_tests stickbend fake_stick_cameras)
# The calibrate, import, cameras and capture commands as a user runs them.
stickbend_add_test(capture_cli_tests SOURCES capture_cli_test.cpp
  LIBS stickbend_capture opencv_imgcodecs opencv_videoio LABELS cpu capture TIMEOUT 45)  # 7 s alone at most
target_compile_definitions(capture_cli_tests PRIVATE STICKBEND_EXE="$<TARGET_FILE:stickbend>")
add_dependencies(capture_cli_tests stickbend)
