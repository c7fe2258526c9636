# The viewer (issue 8): unit tests of its pure parts (camera, layout,
# crosses, readouts, buffer packing) and `emask view` end to end: argument
# errors, no display, and screenshots under xvfb-run.
if(NOT TARGET emask_host_view)
  return()
endif()
emask_add_gtest(emask_view_test
  SOURCES orbit_camera_test.cpp packing_test.cpp
  LIBS emask_host_view)

if(TARGET emask)
  emask_add_gtest(emask_view_cli_test
    SOURCES view_cli_test.cpp
    LIBS emask_host_modelio emask_host_model
    LABELS cli)
  target_compile_definitions(emask_view_cli_test PRIVATE EMASK_BIN="$<TARGET_FILE:emask>")
  add_dependencies(emask_view_cli_test emask)

  # Xvfb + llvmpipe render on the CPU: serial, so that the screenshot timing
  # (the replay runs in real time) does not compete with other heavy tests.
  emask_add_gtest(emask_view_screenshot_test RUN_SERIAL
    SOURCES view_screenshot_test.cpp
    LIBS emask_host_view emask_host_modelio
    LABELS cli)
  target_compile_definitions(emask_view_screenshot_test PRIVATE EMASK_BIN="$<TARGET_FILE:emask>")
  add_dependencies(emask_view_screenshot_test emask)
endif()
