# Tracker tests: unit/ (algorithm pieces, state machine, CLI), accuracy/
# (synthetic spots with known truth, Cramér–Rao bound).
foreach(part IN ITEMS unit accuracy)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
