# Tests of the `emask` CLI: they run the real binary on small generated frame
# sequences (OpenCV is allowed on the host side) and check its CSV output and
# every error path's exit code and message.
if(NOT TARGET emask)
  return()  # host side not built (EMASK_BUILD_HOST=OFF)
endif()
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
emask_add_gtest(emask_track_cli_test
  SOURCES track_cli_test.cpp seed_csv_test.cpp
  LIBS emask_host)
target_compile_definitions(emask_track_cli_test PRIVATE EMASK_BIN="$<TARGET_FILE:emask>")
add_dependencies(emask_track_cli_test emask)

# The head model, warping and rendering (issue 7): one folder per part.
foreach(part formats modelio model mesh texture warp render device cli live view)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
