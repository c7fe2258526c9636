#include "resolve.hpp"

#include <algorithm>
#include <array>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/hid_url.hpp"
#include "toml_reader.hpp"

namespace emask::firmware::detail {

using drivers::Status;
using drivers::StatusCode;

std::string resolve_path(const std::string& path, const std::filesystem::path& base) {
    const std::filesystem::path p(path);
    if (p.is_absolute()) return p.lexically_normal().string();
    return (base / p).lexically_normal().string();
}

std::string resolve_url_path(const std::string& url, const std::filesystem::path& base) {
    static constexpr std::array<std::string_view, 6> kPathSchemes = {"simcam",  "simgpio", "simcan",
                                                                     "hidsock", "rtu",     "v4l2"};
    const auto colon = url.find(':');
    if (colon == std::string::npos) return url;
    const std::string_view scheme = std::string_view(url).substr(0, colon);
    if (std::find(kPathSchemes.begin(), kPathSchemes.end(), scheme) == kPathSchemes.end()) return url;
    const std::string rest = url.substr(colon + 1);
    const auto end = rest.find(':');
    const std::string path = rest.substr(0, end);
    if (path.empty() || std::filesystem::path(path).is_absolute()) return url;
    return std::string(scheme) + ":" + resolve_path(path, base) +
           (end == std::string::npos ? std::string() : rest.substr(end));
}

drivers::Expected<drivers::DeviceUrl> parse_url_with_schemes(const std::string& url, const std::string& file,
                                                             const std::string& key,
                                                             std::initializer_list<std::string_view> schemes,
                                                             std::string_view expected) {
    auto parsed = drivers::parse_device_url(url, file + ": " + key);
    if (!parsed) return parsed.status();
    if (std::find(schemes.begin(), schemes.end(), parsed->scheme) == schemes.end())
        return key_error(file, key,
                         "unknown scheme '" + parsed->scheme + "' in '" + url + "' (expected " +
                             std::string(expected) + ")");
    return parsed;
}

drivers::Expected<drivers::DeviceUrl> parse_camera_url(const std::string& url, const std::string& file,
                                                       const std::string& key) {
    auto parsed = drivers::parse_device_url(url, file + ": " + key);
    if (!parsed) return parsed.status();
    const auto schemes = drivers::camera_schemes();
    if (std::find(schemes.begin(), schemes.end(), parsed->scheme) == schemes.end()) {
        std::string list;
        for (std::string_view s : schemes) list += (list.empty() ? "" : ", ") + std::string(s) + ":";
        return key_error(
            file, key,
            "unknown camera scheme '" + parsed->scheme + "' in '" + url + "' (known: " + list + ")");
    }
    return parsed;
}

drivers::Expected<std::string> complete_modbus_url(const std::string& url, const std::string& file,
                                                   long long slave_id, const std::string& format,
                                                   bool rs485) {
    auto parsed = drivers::parse_device_url(url, file + ": modbus.link");
    if (!parsed) return parsed.status();
    const std::size_t fields = parsed->fields.size();
    const std::string slave = std::to_string(slave_id > 0 ? slave_id : 1);
    if (parsed->scheme == "rtu" && fields == 2)
        return url + ":" + format + ":" + slave + (rs485 ? ":rs485" : "");
    if (parsed->scheme == "tcp" && fields == 2) return url + ":" + slave;
    // A complete URL names its own slave id; a second, different one is a mistake.
    const std::size_t slave_field = parsed->scheme == "rtu" ? 3 : 2;
    if (slave_id > 0 && fields > slave_field && parsed->fields[slave_field] != std::to_string(slave_id))
        return key_error(file, "modbus.slave_id",
                         std::to_string(slave_id) + " differs from the slave id " +
                             parsed->fields[slave_field] + " in modbus.link = \"" + url +
                             "\" (give it once)");
    return url;
}

drivers::Expected<BoardUsbConfig> parse_device_hid_url(const std::string& url, const std::string& file,
                                                       const std::string& key) {
    auto parsed = drivers::parse_device_url(url, file + ": " + key);
    if (!parsed) return parsed.status();
    BoardUsbConfig u;
    u.url = url;
    const std::string what = file + ": " + key;
    if (parsed->scheme == "hidg") {
        auto h = drivers::parse_hidg_url(url, what);
        if (!h) return h.status();
        u.transport = HidTransport::kHidg;
        u.path = h->path;
        u.report_size = h->report_size;
        return u;
    }
    if (parsed->scheme == "hidsock") {
        auto h = drivers::parse_hidsock_url(url, what);
        if (!h) return h.status();
        u.transport = HidTransport::kHidSock;
        u.path = h->path;
        u.report_size = h->report_size.value_or(drivers::kDefaultHidgReportSize);
        return u;
    }
    if (parsed->scheme == "hidapi")
        return key_error(
            file, key,
            "'" + url +
                "' is the host side; the appliance is the USB device (hidg:/dev/hidg0[:64|1024], "
                "or hidsock:PATH on the simulated board)");
    return key_error(
        file, key,
        "unknown scheme '" + parsed->scheme + "' in '" + url + "' (expected hidg:PATH or hidsock:PATH)");
}

}  // namespace emask::firmware::detail
