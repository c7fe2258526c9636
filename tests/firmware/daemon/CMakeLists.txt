# Tests of emaskd's parts (unit) and of the whole daemon against emask-sim (hil).
foreach(part IN ITEMS support state hid storage pipeline light core hil)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
