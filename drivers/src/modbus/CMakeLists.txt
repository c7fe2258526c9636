# emask_drivers_modbus: ModbusLink (libmodbus 3.1.6, rtu: and tcp: URLs) and
# the LightController built on it and on the protocol register map.
pkg_check_modules(EMASK_LIBMODBUS REQUIRED IMPORTED_TARGET libmodbus)

add_library(emask_drivers_modbus STATIC
  modbus_url.cpp
  libmodbus_link.cpp
  light_controller.cpp)
target_link_libraries(emask_drivers_modbus
  PUBLIC emask_drivers_base emask_protocol_modbus
  PRIVATE PkgConfig::EMASK_LIBMODBUS emask_warnings)

# emask-hw light ...
if(TARGET emask-hw)
  target_sources(emask-hw PRIVATE ${PROJECT_SOURCE_DIR}/drivers/tools/light_command.cpp)
  target_link_libraries(emask-hw PRIVATE emask_drivers_modbus)
endif()
