# `emask track --live` (docs/host-live.md): the live options and run of
# `emask track`; the live pipeline itself is emask_host_live.
target_sources(emask_host PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/live_session_flags.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/live_track_command.cpp)
