# emask_protocol: the wire contract shared by device, host and simulators.
# Pure C++20, no I/O, no dependencies beyond the standard library.
add_library(emask_protocol STATIC
  src/error.cpp
  src/crc32.cpp)
add_library(emask::protocol ALIAS emask_protocol)
target_include_directories(emask_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(emask_protocol PRIVATE emask_warnings)
set_target_properties(emask_protocol PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Each wire format adds its own sources to emask_protocol.
foreach(format IN ITEMS hid canopen modbus)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${format}/CMakeLists.txt)
    add_subdirectory(src/${format})
  endif()
endforeach()
