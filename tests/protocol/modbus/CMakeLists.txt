# Modbus light-controller tests (label unit): register map, value codecs,
# plans, block decode, server write decode, PDU codec. Goldens come from
# docs/protocol-modbus.md.
emask_add_gtest(protocol_modbus_test
  SOURCES
    register_map_test.cpp
    values_test.cpp
    requests_test.cpp
  LIBS emask_protocol_modbus)
