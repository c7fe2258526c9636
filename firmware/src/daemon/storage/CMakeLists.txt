# emask_daemon_storage: the storage thread of emaskd
# (docs/firmware-storage-worker.md). Writes sessions to the session store and
# answers list-sessions / fetch-blob / delete-session; PNGs are encoded here,
# off the control loop, with the drivers' PNG writer.
add_library(emask_daemon_storage STATIC
  blob_sender.cpp
  host_replies.cpp
  record_ring.cpp
  session_recorder.cpp
  storage_worker.cpp)
target_link_libraries(emask_daemon_storage
  PUBLIC emask_daemon_common emask_firmware_store emask_drivers_camera
  PRIVATE emask_warnings)
