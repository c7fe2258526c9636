# Drivers: one interface per device class with real and simulated backends
# chosen at run time from board-config URLs (see docs/drivers.md).
# Device side: no OpenCV.
#
#   emask_drivers_base     Status/Expected, device URLs, UniqueFd, clock, sim sockets
#   emask_drivers_FOO      one library per device class, in src/FOO/
#   emask::drivers         all of the above
find_package(PkgConfig REQUIRED)
find_package(CLI11 REQUIRED)

add_library(emask_drivers_base STATIC
  src/status.cpp
  src/device_url.cpp
  src/sim_socket.cpp)
target_include_directories(emask_drivers_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(emask_drivers_base PUBLIC emask_protocol_sim PRIVATE emask_warnings)

add_library(emask_drivers INTERFACE)
add_library(emask::drivers ALIAS emask_drivers)
target_link_libraries(emask_drivers INTERFACE emask_drivers_base)

# emask-hw, the bring-up tool. Each device class adds its subcommand source
# (tools/FOO_command.cpp) with target_sources() in its src/FOO/CMakeLists.txt.
add_executable(emask-hw tools/emask_hw_main.cpp)
target_compile_definitions(emask-hw PRIVATE EMASK_VERSION="${PROJECT_VERSION}")
target_include_directories(emask-hw PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_link_libraries(emask-hw PRIVATE emask::drivers CLI11::CLI11 emask_warnings)

# Device classes, each defining emask_drivers_CLASS (linking emask_drivers_base).
foreach(class IN ITEMS camera gpio modbus can hid)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${class}/CMakeLists.txt)
    add_subdirectory(src/${class})
    target_link_libraries(emask_drivers INTERFACE emask_drivers_${class})
  endif()
endforeach()
