# Firmware tests, one folder per piece (tests/firmware/PART/CMakeLists.txt).
foreach(part IN ITEMS config slitscan store daemon)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
