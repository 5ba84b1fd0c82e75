# Each area registers its tests in its own file below; all use stickbend_add_test.
include(GoogleTest)

# stickbend_add_test(<name> SOURCES ... LIBS ... [LABELS ...])
function(stickbend_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main stickbend_warnings)
  target_compile_definitions(${name} PRIVATE
    STICKBEND_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    STICKBEND_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
file(GLOB area_test_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f IN LISTS area_test_files)
  include(${f})
endforeach()
