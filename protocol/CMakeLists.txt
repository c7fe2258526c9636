# The wire contract shared by device, host and simulators.
# Pure C++20, no I/O, no dependencies beyond the standard library.
#
#   emask_protocol_core     error type, byte access, CRC-32
#   emask_protocol_hid      USB-HID reports and report descriptor
#   emask_protocol_canopen  CiA 301 / CiA 402 frames and state machines
#   emask_protocol_modbus   light-controller register map
#   emask_protocol_sim      the simulator sockets (simcan, simgpio, simcam, hidsock)
#   emask::protocol         all of the above
add_library(emask_protocol_core STATIC
  src/error.cpp
  src/crc32.cpp)
target_include_directories(emask_protocol_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(emask_protocol_core PRIVATE emask_warnings)
set_target_properties(emask_protocol_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(emask_protocol INTERFACE)
add_library(emask::protocol ALIAS emask_protocol)
target_link_libraries(emask_protocol INTERFACE emask_protocol_core)

# Each wire format is its own library in src/FORMAT/CMakeLists.txt, defining
# emask_protocol_FORMAT (linking emask_protocol_core); it is added to the
# umbrella target here.
foreach(format IN ITEMS hid canopen modbus sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${format}/CMakeLists.txt)
    add_subdirectory(src/${format})
    target_link_libraries(emask_protocol INTERFACE emask_protocol_${format})
  endif()
endforeach()
