find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc calib3d videoio)
add_library(stickbend_capture shot.cpp stereo_calibration.cpp chessboard_calibration.cpp import.cpp)
target_link_libraries(stickbend_capture
  PUBLIC stickbend_geometry nlohmann_json::nlohmann_json opencv_core
  PRIVATE opencv_imgcodecs opencv_imgproc opencv_calib3d opencv_videoio stickbend_warnings)
target_include_directories(stickbend_capture PUBLIC ${OpenCV_INCLUDE_DIRS})
