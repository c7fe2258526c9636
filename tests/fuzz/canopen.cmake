# CANopen fuzzers (corpora in corpus/canopen_frames/ and corpus/canopen_sdo/).
#   canopen_frames  any 16-byte struct can_frame image through every decoder;
#                   accepted frames re-encode to the same meaningful bytes
#   canopen_sdo     a byte stream drives an SdoClient / SdoServer transfer
#                   through real, dropped, corrupted and invented frames
emask_add_fuzzer(canopen_frames SOURCES ${CMAKE_CURRENT_LIST_DIR}/canopen_frames.cpp LIBS emask_protocol_canopen)
emask_add_fuzzer(canopen_sdo SOURCES ${CMAKE_CURRENT_LIST_DIR}/canopen_sdo.cpp LIBS emask_protocol_canopen)
