# USB-HID decoders (docs/protocol.md §1): one fuzzer per decoder. Each checks
# that every accepted input re-encodes to the same bytes.
foreach(fuzzer IN ITEMS
    hid_centroid_frame
    hid_status
    hid_reply
    hid_blob_chunk
    hid_command
    hid_input_report
    hid_info_reply
    hid_session_list
    hid_fetch_blob_reply)
  emask_add_fuzzer(${fuzzer} SOURCES ${CMAKE_CURRENT_LIST_DIR}/${fuzzer}.cpp LIBS emask_protocol_hid)
endforeach()
