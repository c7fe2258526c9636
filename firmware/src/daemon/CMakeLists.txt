# emaskd's parts (docs/firmware.md). Internal headers live next to their
# sources and are included as "daemon/PART/NAME.hpp"; nothing here is a
# public API. One static library per part, each in PART/CMakeLists.txt:
#
#   emask_daemon_common    header-only: bounded queues, the frame/record sinks, logging
#   emask_daemon_state     the state machine, command admission, light limits, strobe timing (pure)
#   emask_daemon_hid       the HID service thread (commands in; replies, status, frames, blobs out)
#   emask_daemon_storage   the storage thread (sessions on disk, list/fetch/delete for the host)
#   emask_daemon_pipeline  the per-frame tracking and slit-scan paths (real-time, allocation-free)
#   emask_daemon_light     the light-controller thread (Modbus, watchdog, health)
#   emask_daemon_core      the control loop and the safety supervisor; emaskd itself
add_library(emask_daemon_common STATIC common/log.cpp)
target_include_directories(emask_daemon_common PUBLIC ${PROJECT_SOURCE_DIR}/firmware/src)
target_link_libraries(emask_daemon_common PUBLIC emask_drivers_base emask_protocol_hid PRIVATE emask_warnings)

foreach(part IN ITEMS state hid storage pipeline light core)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
