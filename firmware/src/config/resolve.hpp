// URL helpers shared by the TOML and JSON readers: relative paths, scheme
// checks, completing a short Modbus URL. Every error names FILE and KEY.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>

#include "emask/drivers/device_url.hpp"
#include "emask/drivers/status.hpp"
#include "emask/firmware/board_config.hpp"

namespace emask::firmware::detail {

// `path` made absolute against `base` when relative (lexically normalised).
std::string resolve_path(const std::string& path, const std::filesystem::path& base);

// For schemes whose first field is a filesystem path (simcam, simgpio,
// simcan, hidsock, rtu, v4l2): that path resolved against `base`; other
// URLs unchanged.
std::string resolve_url_path(const std::string& url, const std::filesystem::path& base);

// Parses `url` and checks its scheme is one of `schemes`. Errors
// (kInvalidArgument): "FILE: KEY = "URL": ..." from parse_device_url, or
// "FILE: KEY: unknown scheme 'x' in 'URL' (expected `expected`)".
drivers::Expected<drivers::DeviceUrl> parse_url_with_schemes(const std::string& url, const std::string& file,
                                                             const std::string& key,
                                                             std::initializer_list<std::string_view> schemes,
                                                             std::string_view expected);

// As parse_url_with_schemes with drivers::camera_schemes().
drivers::Expected<drivers::DeviceUrl> parse_camera_url(const std::string& url, const std::string& file,
                                                       const std::string& key);

// rtu:DEVICE:BAUD -> rtu:DEVICE:BAUD:FORMAT:SLAVE[:rs485] and tcp:IP:PORT ->
// tcp:IP:PORT:UNIT; a complete URL is returned unchanged, but its slave id
// must equal `slave_id` when that is given (> 0). `slave_id` 0 means 1.
// Errors (kInvalidArgument) name FILE and modbus.slave_id / modbus.link.
drivers::Expected<std::string> complete_modbus_url(const std::string& url, const std::string& file,
                                                   long long slave_id, const std::string& format, bool rs485);

// hidg: or hidsock: (the device side). Errors: the drivers' parsers', or
// hidapi: (the host side) and unknown schemes, naming FILE and KEY.
drivers::Expected<BoardUsbConfig> parse_device_hid_url(const std::string& url, const std::string& file,
                                                       const std::string& key);

}  // namespace emask::firmware::detail
