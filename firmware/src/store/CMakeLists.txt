# emask_firmware_store: the crash-safe session store (docs/firmware-store.md).
# Standard library + POSIX + nlohmann_json (header-only) + protocol (CRC-32,
# blob names, session entry types).
find_package(nlohmann_json REQUIRED)
add_library(emask_firmware_store STATIC
  posix_io.cpp
  manifest.cpp
  session_store.cpp
  session_writer.cpp)
target_include_directories(emask_firmware_store PUBLIC ${PROJECT_SOURCE_DIR}/firmware/include)
target_link_libraries(emask_firmware_store
  PUBLIC emask_protocol_core emask_protocol_hid nlohmann_json::nlohmann_json
  PRIVATE emask_warnings)
