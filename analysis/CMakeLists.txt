find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(stickbend_analysis bend_angles.cpp bend_peak.cpp evaluate.cpp strain.cpp plot.cpp bend_plot.cpp shot_summary.cpp)
target_link_libraries(stickbend_analysis
  PUBLIC stickbend_template nlohmann_json::nlohmann_json
  PRIVATE stickbend_capture stickbend_geometry stickbend_fem opencv_imgproc opencv_imgcodecs stickbend_warnings)
