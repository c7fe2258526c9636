# emask_protocol_hid: USB-HID reports, their codecs and the report descriptor
# (docs/protocol.md §1). Standard library only.
add_library(emask_protocol_hid STATIC
  report.cpp
  descriptor.cpp
  coordinates.cpp
  centroid_frame.cpp
  frame_assembler.cpp
  status.cpp
  opcode.cpp
  command.cpp
  reply.cpp
  reply_payloads.cpp
  blob_chunk.cpp
  blob_receiver.cpp
  input_report.cpp
  random_messages.cpp)
target_link_libraries(emask_protocol_hid
  PUBLIC emask_protocol_core
  PRIVATE emask_warnings)
set_target_properties(emask_protocol_hid PROPERTIES POSITION_INDEPENDENT_CODE ON)
