find_package(embree 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core)
add_library(stickbend_synth ray_renderer.cpp primitives.cpp rig.cpp stick_motion.cpp rink_scene.cpp synthesize.cpp)
target_link_libraries(stickbend_synth
  PUBLIC stickbend_geometry stickbend_capture stickbend_template stickbend_analysis opencv_core
  PRIVATE embree stickbend_warnings)
target_include_directories(stickbend_synth PUBLIC ${OpenCV_INCLUDE_DIRS})
