add_library(stickbend_analysis bend_angles.cpp evaluate.cpp)
target_link_libraries(stickbend_analysis
  PUBLIC stickbend_template nlohmann_json::nlohmann_json
  PRIVATE stickbend_capture stickbend_geometry stickbend_warnings)
