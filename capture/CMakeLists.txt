find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc calib3d videoio)
find_package(PkgConfig REQUIRED)
# GLOBAL: the tests' fake cameras (tests/support) link it too.
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET GLOBAL aravis-0.8)
add_library(stickbend_capture shot.cpp stereo_calibration.cpp chessboard_calibration.cpp import.cpp
  acquisition.cpp capture_shot.cpp aravis_source.cpp shot_trigger.cpp replay_source.cpp)
target_link_libraries(stickbend_capture
  PUBLIC stickbend_geometry nlohmann_json::nlohmann_json opencv_core
  PRIVATE opencv_imgcodecs opencv_imgproc opencv_calib3d opencv_videoio PkgConfig::ARAVIS stickbend_warnings)
target_include_directories(stickbend_capture PUBLIC ${OpenCV_INCLUDE_DIRS})
