# The viewer: result reading, camera and colours (CPU), the off-screen renderer on lavapipe with
# validation, `stickbend render` on good and bad input, and the window under Xvfb.
stickbend_add_test(viewer_tests SOURCES viewer_test.cpp LIBS stickbend_viewer stickbend_template stickbend_synth stickbend_capture LABELS gpu
  SLOW LiveWindowCommand.ReplayedShotIsShownUnderXvfbUntilItsPeak 60)  # 8 s alone
target_compile_definitions(viewer_tests PRIVATE STICKBEND_EXE="$<TARGET_FILE:stickbend>")
add_dependencies(viewer_tests stickbend)
