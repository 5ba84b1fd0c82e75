# The viewer: one mesh renderer (Vulkan graphics) that draws off-screen for `stickbend render`
# and into a GLFW window with Dear ImGui panels for `stickbend view` and `stickbend live`. GLFW
# stays in the window code (window_loop.cpp, view_input.cpp), ImGui there and in the panels
# (view_panels.cpp, live_window.cpp); Vulkan in the renderer and window files.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs videoio)
find_package(glfw3 3.3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui stb)

stickbend_embed_shaders(TARGET stickbend_viewer_shaders INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/shaders
  SHADERS
    shaders/mesh_vert.vert
    shaders/mesh_frag.frag)

add_library(stickbend_viewer STATIC
  result.cpp
  scene.cpp
  vulkan_device.cpp
  offscreen.cpp
  camera_overlay.cpp
  render_command.cpp
  view_input.cpp
  view_panels.cpp
  live_window.cpp
  view_renderer.cpp
  window_loop.cpp
  window.cpp
  live_window.cpp
  commands.cpp)
target_include_directories(stickbend_viewer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stickbend_viewer
  PUBLIC stickbend_geometry stickbend_capture opencv_core CLI11::CLI11
  # libimgui.a's Vulkan backend calls the loader's exported functions, hence Vulkan::Vulkan.
  PRIVATE stickbend_viewer_shaders stickbend_gpu_runtime stickbend_template nlohmann_json::nlohmann_json PkgConfig::IMGUI glfw
          Vulkan::Vulkan ${CMAKE_DL_LIBS}
          opencv_imgproc opencv_calib3d opencv_imgcodecs opencv_videoio stickbend_warnings)
