# emask_sim_light: the virtual light controller (docs/sim/light.md), a real
# libmodbus slave serving the protocol register map over a pty (RTU) and
# loopback TCP, with its watchdog and thermal model.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(EMASK_SIM_LIBMODBUS REQUIRED IMPORTED_TARGET libmodbus)

add_library(emask_sim_light STATIC
  light_model.cpp
  virtual_light.cpp)
target_include_directories(emask_sim_light PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(emask_sim_light
  PUBLIC emask_sim_world emask_protocol_modbus Threads::Threads
  PRIVATE PkgConfig::EMASK_SIM_LIBMODBUS emask_warnings)

set(light_test_dir ${CMAKE_CURRENT_SOURCE_DIR}/../../test/light)

# The model alone: watchdog, thermal, validation, on a synthetic clock.
emask_add_gtest(sim_light_model_test
  SOURCES ${light_test_dir}/light_model_test.cpp
  LIBS emask_sim_light)
target_include_directories(sim_light_model_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The firmware's own Modbus master (and Debian's mbpoll) against the running
# virtual controller over the pty and over TCP.
emask_add_gtest(sim_light_test
  SOURCES ${light_test_dir}/virtual_light_test.cpp
  LIBS emask_sim_light emask_drivers_modbus
  LABELS hil)
