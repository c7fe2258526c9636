# Unit tests of the session store (docs/firmware-store.md).
emask_add_gtest(firmware_store_test
  SOURCES
    store_write_test.cpp
    store_recovery_test.cpp
    store_fetch_test.cpp
    store_retention_test.cpp
  LIBS emask_firmware_store emask_protocol_hid)
