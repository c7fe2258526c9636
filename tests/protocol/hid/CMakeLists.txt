# USB-HID wire format: golden vectors (from docs/protocol.md), bounds,
# randomized round trips, descriptor walk, reassembly helpers.
emask_add_gtest(protocol_hid_test
  SOURCES
    capacity_test.cpp
    descriptor_test.cpp
    centroid_frame_test.cpp
    status_test.cpp
    reply_test.cpp
    command_test.cpp
    blob_chunk_test.cpp
    dispatch_test.cpp
    frame_assembler_test.cpp
    roundtrip_test.cpp
  LIBS emask_protocol_hid)
