# Each area registers its tests in its own file below; all use stickbend_add_test.
include(GoogleTest)

# stickbend_add_test(<name> SOURCES ... LIBS ... LABELS ... [TIMEOUT s] [SLOW <test> <s> ...])
# Every test gets a ctest timeout of about 3x its time alone on the 2-core CI machine (lavapipe
# for the GPU), so that a hang fails fast: TIMEOUT for the executable's tests (default 30 s, the
# floor), and SLOW names the tests over about 15 s with their own; those are labelled `slow` too.
# Labels: cpu, gpu, capture, slow (and the area's name). The fast set: ctest -LE slow.
function(stickbend_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS;SLOW" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 30)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main stickbend_warnings)
  target_compile_definitions(${name} PRIVATE
    STICKBEND_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    STICKBEND_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  # Labels and timeouts are set after discovery, by a file ctest reads after the discovered
  # tests: gtest_discover_tests' PROPERTIES cannot carry a list such as two labels.
  set(properties "")
  set(slow_names "")
  set(slow_list ${ARG_SLOW})
  set(k 0)
  while(slow_list)
    list(POP_FRONT slow_list test seconds)
    if(NOT seconds MATCHES "^[0-9]+$")
      message(FATAL_ERROR "stickbend_add_test(${name}): SLOW wants <test> <seconds> pairs, got ${test} ${seconds}")
    endif()
    list(APPEND slow_names ${test})
    math(EXPR k "${k} + 1")
    gtest_discover_tests(${name} TEST_FILTER "${test}" TEST_LIST ${name}_slow_${k} DISCOVERY_TIMEOUT 60)
    string(APPEND properties
      "if(${name}_slow_${k})\n"
      "  set_tests_properties(\${${name}_slow_${k}} PROPERTIES LABELS \"${ARG_LABELS};slow\" TIMEOUT ${seconds})\n"
      "else()  # a SLOW name that matches no test fails, so a rename cannot drop its timeout unseen\n"
      "  add_test(${name}.no_test_${test} \"${CMAKE_COMMAND}\" -E false)\n"
      "endif()\n")
  endwhile()
  set(fast_filter "*")
  if(slow_names)
    list(JOIN slow_names ":" joined)
    set(fast_filter "-${joined}")
  endif()
  gtest_discover_tests(${name} TEST_FILTER "${fast_filter}" TEST_LIST ${name}_fast DISCOVERY_TIMEOUT 60)
  string(APPEND properties
    "if(${name}_fast)\n"
    "  set_tests_properties(\${${name}_fast} PROPERTIES LABELS \"${ARG_LABELS}\" TIMEOUT ${ARG_TIMEOUT})\n"
    "endif()\n")
  # A test that starts Xvfb says so in its name; they run one at a time: started together,
  # one's client now and then fails to open its own display (seen with ctest -j2 and -j3).
  set(lists ${name}_fast)
  if(k GREATER 0)
    foreach(i RANGE 1 ${k})
      list(APPEND lists ${name}_slow_${i})
    endforeach()
  endif()
  string(APPEND properties
    "foreach(t IN LISTS ${lists})\n"
    "  if(t MATCHES \"Xvfb\")\n"
    "    set_tests_properties(\"\${t}\" PROPERTIES RESOURCE_LOCK xvfb)\n"
    "  endif()\n"
    "endforeach()\n")
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/${name}_properties.cmake" "${properties}")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${CMAKE_CURRENT_BINARY_DIR}/${name}_properties.cmake")
endfunction()

file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
file(GLOB area_test_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f IN LISTS area_test_files)
  include(${f})
endforeach()
