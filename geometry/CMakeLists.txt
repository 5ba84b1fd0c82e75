add_library(stickbend_geometry files.cpp mesh_io.cpp rigid_fit.cpp stats.cpp subprocess.cpp)
target_include_directories(stickbend_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stickbend_geometry PUBLIC Eigen3::Eigen PRIVATE stickbend_warnings)
