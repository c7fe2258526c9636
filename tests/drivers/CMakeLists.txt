emask_add_gtest(drivers_base_test SOURCES device_url_test.cpp status_test.cpp LIBS emask_drivers_base)

# One folder per device class.
foreach(class IN ITEMS camera gpio modbus can hid)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${class}/CMakeLists.txt)
    add_subdirectory(${class})
  endif()
endforeach()
