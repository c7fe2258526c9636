# emask_protocol_modbus: the light controller's register map as data, value
# codecs, master write/read plans, server-side request decoding.
# Register map: docs/protocol-modbus.md.
add_library(emask_protocol_modbus STATIC
  light_channel.cpp
  register_map.cpp
  values.cpp
  requests.cpp
  pdu.cpp)
target_link_libraries(emask_protocol_modbus PUBLIC emask_protocol_core PRIVATE emask_warnings)
set_target_properties(emask_protocol_modbus PROPERTIES POSITION_INDEPENDENT_CODE ON)
