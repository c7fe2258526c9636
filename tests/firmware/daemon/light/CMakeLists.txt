# The light worker: its health rules and request queue (pure), and the
# worker thread end to end against the simulator's virtual light controller
# over Modbus TCP on loopback, in-process (each test well under a second).
emask_add_gtest(daemon_light_test
  SOURCES light_health_test.cpp light_requests_test.cpp light_worker_test.cpp
  LIBS emask_daemon_light emask_sim_light emask_sim_world)
