# Stick template: procedural stick, remeshing, tetgen, labels, bundle, CLI.
stickbend_add_test(template_tests
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/template_surface_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/template_build_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/template_cli_test.cpp
    ${PROJECT_SOURCE_DIR}/app/template_command.cpp
  LIBS stickbend_template CLI11::CLI11
  LABELS cpu template)
