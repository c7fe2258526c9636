# Host side: the `emask` CLI (and later the viewer). OpenCV is allowed here.
find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)

# Everything but main() lives in a library so tests can link it.
add_library(emask_host STATIC
  src/cli/protocol_command.cpp
  src/cli/track_command.cpp
  src/cli/slitscan_command.cpp
  src/io/seed_csv.cpp
  src/io/frames.cpp
  src/io/overlay.cpp
  src/cli/protocol_selftest_hid.cpp
)
target_include_directories(emask_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(emask_host
  PUBLIC emask::protocol CLI11::CLI11 ${OpenCV_LIBS}
  PRIVATE emask_warnings)

# emask track: the spot tracker, offline.
target_link_libraries(emask_host PUBLIC emask::tracker)

# emask slitscan: the daemon's panorama assembler, offline.
target_link_libraries(emask_host PUBLIC emask_firmware_slitscan)

add_executable(emask src/main.cpp)
target_compile_definitions(emask PRIVATE EMASK_VERSION="${PROJECT_VERSION}")
target_link_libraries(emask PRIVATE emask_host emask_warnings)
