# emask_sim_drive: the virtual CiA 402 turntable drive, a CanNode on the sim's
# CAN bus (docs/sim/drive.md). Its tests drive it frame by frame, and run the
# firmware's real TurntableMaster against it on the in-memory CAN bus.
add_library(emask_sim_drive STATIC
  virtual_drive.cpp
  table_physics.cpp
  drive_od.cpp
  drive_comm.cpp
  drive_motion.cpp)
target_link_libraries(emask_sim_drive PUBLIC emask_sim_world emask_protocol_canopen PRIVATE emask_warnings)

set(_drive_test ${CMAKE_CURRENT_SOURCE_DIR}/../../test/drive)
emask_add_gtest(emask_sim_drive_test
  SOURCES ${_drive_test}/drive_test_support.cpp
          ${_drive_test}/drive_comm_test.cpp
          ${_drive_test}/drive_cia402_test.cpp
          ${_drive_test}/drive_physics_test.cpp
  LIBS emask_sim_drive)

emask_add_gtest(emask_sim_drive_master_test
  SOURCES ${_drive_test}/drive_master_test.cpp
  LIBS emask_sim_drive emask_drivers_can)

# The same master across the real simulator bus (simcan socket + CanHub), in real time.
emask_add_gtest(emask_sim_drive_simcan_test
  SOURCES ${_drive_test}/drive_over_simcan_test.cpp
  LIBS emask_sim_drive emask_sim_can emask_drivers_can
  LABELS hil)
