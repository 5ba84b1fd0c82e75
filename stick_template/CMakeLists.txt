# The stick template: procedural stick, remeshing (CGAL), tetrahedralization (the tetgen
# program), automatic labels, and the template bundle on disk.
add_library(stickbend_template
  labels.cpp
  procedural.cpp
  remesh.cpp
  stick_template.cpp
  surface.cpp
  tetgen.cpp
  tetgen_format.cpp)
target_link_libraries(stickbend_template
  PUBLIC stickbend_geometry Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE CGAL::CGAL stickbend_warnings)
target_compile_definitions(stickbend_template PRIVATE STICKBEND_TETGEN_EXECUTABLE="${TETGEN_EXECUTABLE}")
# CGAL's headers are not warning-clean under our flags.
get_target_property(cgal_includes CGAL::CGAL INTERFACE_INCLUDE_DIRECTORIES)
if(cgal_includes)
  target_include_directories(stickbend_template SYSTEM PRIVATE ${cgal_includes})
endif()
