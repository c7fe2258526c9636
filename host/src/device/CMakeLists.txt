# emask_host_device: the host end of the appliance's USB-HID link
# (docs/host-device.md): DeviceClient, discovery, resumable session pull.
# OpenCV-free, so the whole-daemon test harness can use it too.
find_package(nlohmann_json REQUIRED)
add_library(emask_host_device STATIC
  device_client.cpp
  reply_check.cpp
  discovery.cpp
  session_files.cpp
  session_pull.cpp
)
target_include_directories(emask_host_device PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(emask_host_device
  PUBLIC emask::drivers emask::protocol
  PRIVATE nlohmann_json::nlohmann_json emask_warnings)
