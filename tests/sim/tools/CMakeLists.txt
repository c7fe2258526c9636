# Tools that turn the virtual subject into inputs for the host's head model
# (issue 7, docs/host-simtools.md):
#   emask-sim-head         a virtual Cyberware scan (range + texture) with scanner defects
#   emask-sim-performance  the tracking camera's frames of the performance, seeds,
#                          truth and the warp map's landmark layout
# They use the renderer's internal subject (tests/sim/src/render) for the
# geometry the public render.hpp does not expose.
find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(emask_sim_tools STATIC
  virtual_scan.cpp
  face_landmarks.cpp
  performance_writer.cpp)
target_include_directories(emask_sim_tools PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_CURRENT_SOURCE_DIR}/../src/render)
target_link_libraries(emask_sim_tools
  PUBLIC emask_sim_render emask_host_formats ${OpenCV_LIBS}
  PRIVATE emask_warnings)

add_executable(emask-sim-head sim_head_main.cpp)
target_link_libraries(emask-sim-head PRIVATE emask_sim_tools CLI11::CLI11 emask_warnings)
target_compile_definitions(emask-sim-head PRIVATE EMASK_SIM_DATA_DIR="${EMASK_SIM_DATA_DIR}")

add_executable(emask-sim-performance sim_performance_main.cpp)
target_link_libraries(emask-sim-performance PRIVATE emask_sim_tools CLI11::CLI11 emask_warnings)
target_compile_definitions(emask-sim-performance PRIVATE EMASK_SIM_DATA_DIR="${EMASK_SIM_DATA_DIR}")

# The seed reader of `emask track`, compiled in directly: the test checks the
# seeds against the real parser without linking the whole CLI library.
emask_add_gtest(emask_sim_tools_test
  SOURCES
    test/virtual_scan_test.cpp
    test/face_landmarks_test.cpp
    test/performance_writer_test.cpp
    ${PROJECT_SOURCE_DIR}/host/src/io/seed_csv.cpp
  LIBS emask_sim_tools emask::tracker
  LABELS unit)
target_include_directories(emask_sim_tools_test PRIVATE ${PROJECT_SOURCE_DIR}/host/src)
target_compile_definitions(emask_sim_tools_test PRIVATE
  EMASK_SIM_DATA_DIR="${EMASK_SIM_DATA_DIR}"
  EMASK_SIM_HEAD="$<TARGET_FILE:emask-sim-head>")
add_dependencies(emask_sim_tools_test emask-sim-head)

# Issue 8's tools, one fragment per owner: the live warp's map for the sim
# camera (live_tools.cmake) and the demo's scoring and re-rendering
# (demo_tools.cmake).
foreach(fragment live_tools demo_tools throughput_tools)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${fragment}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${fragment}.cmake)
  endif()
endforeach()
