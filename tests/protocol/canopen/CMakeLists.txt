# CANopen tests (label unit): frames and services, SDO codecs and state
# machines, PDO mapping and drive setup, CiA 402. Goldens come from
# docs/protocol-canopen.md.
emask_add_gtest(protocol_canopen_test
  SOURCES
    can_frame_layout_test.cpp
    services_test.cpp
    sdo_codec_test.cpp
    sdo_transfer_test.cpp
    pdo_test.cpp
    cia402_test.cpp
  LIBS emask_protocol_canopen)
