# emask_drivers_hid: HidEndpoint, the report-level USB-HID link, with the
# device side on the f_hid gadget node (hidg:) and the host side on hidapi
# 0.13.1's hidraw backend (hidapi:), and both sides on the simulator's
# virtual HID link (hidsock:, docs/sim/hid.md); see docs/drivers.md "HID endpoint".
# Also emask-hid-descriptor, which writes the protocol's report descriptor for
# the gadget script, and `emask-hw hid`.
pkg_check_modules(EMASK_HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)

add_library(emask_drivers_hid STATIC
  hid_endpoint.cpp
  hid_url.cpp
  hidg_endpoint.cpp
  hidapi_session.cpp
  hidapi_endpoint.cpp
  hidsock_endpoint.cpp)
target_link_libraries(emask_drivers_hid
  PUBLIC emask_drivers_base emask_protocol_hid
  PRIVATE PkgConfig::EMASK_HIDAPI emask_warnings)

# Needs nothing but the protocol, so it runs wherever the gadget is set up.
add_executable(emask-hid-descriptor ${PROJECT_SOURCE_DIR}/drivers/tools/hid_descriptor_main.cpp)
target_compile_definitions(emask-hid-descriptor PRIVATE EMASK_VERSION="${PROJECT_VERSION}")
target_link_libraries(emask-hid-descriptor PRIVATE emask_protocol_hid CLI11::CLI11 emask_warnings)

target_sources(emask-hw PRIVATE ${PROJECT_SOURCE_DIR}/drivers/tools/hid_command.cpp)
target_link_libraries(emask-hw PRIVATE emask_drivers_hid)
