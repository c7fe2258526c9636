# The live viewer `emask view` (issue 8): GLFW + OpenGL 3.3 core + Dear ImGui
# (Debian's libimgui-dev: the static libimgui.a carries the glfw and opengl3
# backends). The pure parts (camera, layout, crosses, readouts, packing) are
# in the same library; their tests need no display.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
find_package(glfw3 REQUIRED)
find_package(OpenGL REQUIRED)

add_library(emask_host_view STATIC
  orbit_camera.cpp
  mesh_packing.cpp
  window_layout.cpp
  crosses.cpp
  readouts.cpp
  framebuffer_image.cpp
  head_renderer.cpp
  panels.cpp
  viewer.cpp
)
target_include_directories(emask_host_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
# imgui.h and the backends' headers (imgui_impl_glfw.h) are included by name.
target_include_directories(emask_host_view SYSTEM PRIVATE /usr/include/imgui/backends)
target_link_libraries(emask_host_view
  PUBLIC emask_host_live emask_host_model ${OpenCV_LIBS}
  PRIVATE PkgConfig::IMGUI glfw OpenGL::GL emask::drivers emask_warnings)
