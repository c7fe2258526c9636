# emask_protocol_canopen: CiA 301 frames (NMT, heartbeat, SYNC, EMCY, SDO,
# PDO), the SDO client/server state machines and the CiA 402 drive profile.
# Wire format: docs/protocol-canopen.md.
add_library(emask_protocol_canopen STATIC
  frame.cpp
  cob_id.cpp
  nmt.cpp
  sync.cpp
  emcy.cpp
  sdo_abort.cpp
  sdo.cpp
  sdo_client.cpp
  sdo_server.cpp
  pdo.cpp
  drive_setup.cpp
  cia402.cpp
  units.cpp)
target_link_libraries(emask_protocol_canopen PUBLIC emask_protocol_core PRIVATE emask_warnings)
set_target_properties(emask_protocol_canopen PROPERTIES POSITION_INDEPENDENT_CODE ON)
