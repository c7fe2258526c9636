# emask_drivers_camera: the Camera interface, its V4L2, libcamera and
# simulator (simcam, docs/sim/camera.md) backends, and the PNG writer (see
# docs/drivers.md). No OpenCV, no libv4l2: frames are read in place from the
# driver's buffers, and libv4l2's format emulation would copy every one.
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)

add_library(emask_drivers_camera STATIC
  camera.cpp
  camera_backends.cpp
  config_diff.cpp
  frame_timing.cpp
  plane_layout.cpp
  image_convert.cpp
  png_writer.cpp
  v4l2_formats.cpp
  v4l2_io.cpp
  v4l2_camera.cpp
  libcamera_camera.cpp
  simcam_camera.cpp)
# src/ is PRIVATE: internals are included as "camera/....hpp" here and by
# the unit tests of the pure parts.
target_include_directories(emask_drivers_camera PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(emask_drivers_camera
  PUBLIC emask_drivers_base
  PRIVATE PkgConfig::LIBCAMERA PkgConfig::LIBPNG emask_warnings)

target_sources(emask-hw PRIVATE ${PROJECT_SOURCE_DIR}/drivers/tools/camera_command.cpp)
target_link_libraries(emask-hw PRIVATE emask_drivers_camera)
