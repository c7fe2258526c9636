# `emask view` (the viewer helper's fragment): the command and its --live source.
target_sources(emask_host PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/view_command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/view_live_source.cpp)
