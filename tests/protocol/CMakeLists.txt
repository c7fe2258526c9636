# Protocol tests: one folder per wire format, plus the shared core.
emask_add_gtest(protocol_core_test SOURCES core_test.cpp LIBS emask_protocol_core)

foreach(format IN ITEMS hid canopen modbus sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${format}/CMakeLists.txt)
    add_subdirectory(${format})
  endif()
endforeach()
