add_library(stickbend_geometry files.cpp mesh_io.cpp parallel.cpp rigid_fit.cpp stats.cpp subprocess.cpp)
target_include_directories(stickbend_geometry PUBLIC ${PROJECT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(stickbend_geometry PUBLIC Eigen3::Eigen PRIVATE Threads::Threads stickbend_warnings)
