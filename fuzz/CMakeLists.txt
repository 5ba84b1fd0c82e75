# Fuzz targets for the readers of files a user hands us (issue 14). In the normal build each is a
# replay program that ctest runs over its corpus (corpus/<target>/: seeds, and every crash that
# fuzzing found, kept as a regression test). With STICKBEND_FUZZ (clang with libFuzzer,
# scripts/fuzz.sh) they are fuzzers, built with ASan and UBSan.
function(stickbend_fuzz_target name source)
  cmake_parse_arguments(ARG "" "" "LIBS;DEFINES" ${ARGN})
  if(STICKBEND_FUZZ)
    add_executable(${name} ${source})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${name} ${source} replay_main.cpp)
    file(GLOB inputs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}/*)
    add_test(NAME FuzzCorpus.${name} COMMAND ${name} ${inputs})
    set_tests_properties(FuzzCorpus.${name} PROPERTIES LABELS "cpu;fuzz" TIMEOUT 30)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} stickbend_warnings)
  add_dependencies(fuzz_targets ${name})
endfunction()

add_custom_target(fuzz_targets)
stickbend_fuzz_target(fuzz_mesh_ply mesh_fuzz.cpp LIBS stickbend_geometry DEFINES STICKBEND_FUZZ_EXTENSION=".ply")
stickbend_fuzz_target(fuzz_mesh_obj mesh_fuzz.cpp LIBS stickbend_geometry DEFINES STICKBEND_FUZZ_EXTENSION=".obj")
stickbend_fuzz_target(fuzz_mesh_stl mesh_fuzz.cpp LIBS stickbend_geometry DEFINES STICKBEND_FUZZ_EXTENSION=".stl")
stickbend_fuzz_target(fuzz_calibration calibration_fuzz.cpp LIBS stickbend_capture)
stickbend_fuzz_target(fuzz_shot_json shot_fuzz.cpp LIBS stickbend_capture DEFINES STICKBEND_FUZZ_FILE="shot.json")
stickbend_fuzz_target(fuzz_frames_csv shot_fuzz.cpp LIBS stickbend_capture DEFINES STICKBEND_FUZZ_FILE="frames.csv")
stickbend_fuzz_target(fuzz_labels labels_fuzz.cpp LIBS stickbend_template)
