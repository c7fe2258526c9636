#include "emask/drivers/hid_url.hpp"

#include <cstdio>
#include <string>

#include "emask/drivers/device_url.hpp"

namespace emask::drivers {
namespace {

namespace hid = emask::protocol::hid;

Status invalid(std::string_view config_key, std::string_view url, const std::string& why) {
    return Status(StatusCode::kInvalidArgument,
                  std::string(config_key) + " = \"" + std::string(url) + "\": " + why);
}

}  // namespace

std::string format_usb_id(std::uint16_t vendor_id, std::uint16_t product_id) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%04x:%04x", vendor_id, product_id);
    return buf;
}

Expected<HidgUrl> parse_hidg_url(std::string_view url, std::string_view config_key) {
    auto parsed = parse_device_url(url, config_key);
    if (!parsed) return parsed.status();
    if (parsed->scheme != "hidg")
        return invalid(config_key, url, "not a hidg: URL (expected hidg:/dev/hidgN)");
    const auto& fields = parsed->fields;
    if (fields.size() > 2)
        return invalid(config_key, url, "too many fields (expected hidg:/dev/hidgN[:64|1024])");
    HidgUrl out;
    out.url = std::string(url);
    out.path = fields[0];
    if (out.path.empty() || out.path[0] != '/')
        return invalid(config_key, url, "the device path must be absolute, e.g. hidg:/dev/hidg0");
    if (fields.size() == 2) {
        auto n = parse_int_field(fields[1], 0, 65535, config_key);
        const auto size = n ? hid::report_size_for_length(static_cast<std::size_t>(*n)) : std::nullopt;
        if (!size) {
            return invalid(config_key, url,
                           "report size \"" + fields[1] +
                               "\" must be 64 (full speed) or 1024 (high speed), the gadget's report_length");
        }
        out.report_size = *size;
    }
    return out;
}

Expected<HidSockUrl> parse_hidsock_url(std::string_view url, std::string_view config_key) {
    auto parsed = parse_device_url(url, config_key);
    if (!parsed) return parsed.status();
    if (parsed->scheme != "hidsock")
        return invalid(config_key, url, "not a hidsock: URL (expected hidsock:PATH[:64|1024])");
    const auto& fields = parsed->fields;
    if (fields.size() > 2)
        return invalid(config_key, url,
                       "too many fields (expected hidsock:PATH[:64|1024]; the path cannot contain ':')");
    HidSockUrl out;
    out.url = std::string(url);
    out.path = fields[0];
    if (out.path.empty())
        return invalid(config_key, url, "empty socket path, e.g. hidsock:/run/emask-sim/hid.sock");
    if (fields.size() == 2) {
        auto n = parse_int_field(fields[1], 0, 65535, config_key);
        const auto size = n ? hid::report_size_for_length(static_cast<std::size_t>(*n)) : std::nullopt;
        if (!size) {
            return invalid(config_key, url,
                           "report size \"" + fields[1] + "\" must be 64 (full speed) or 1024 (high speed)");
        }
        out.report_size = *size;
    }
    return out;
}

Expected<HidApiUrl> parse_hidapi_url(std::string_view url, std::string_view config_key) {
    auto parsed = parse_device_url(url, config_key);
    if (!parsed) return parsed.status();
    if (parsed->scheme != "hidapi")
        return invalid(config_key, url, "not a hidapi: URL (expected hidapi:VID:PID[:SERIAL])");
    const auto& fields = parsed->fields;
    if (fields.size() < 2 || fields[0].empty() || fields[1].empty())
        return invalid(config_key, url,
                       "expected hidapi:VID:PID[:SERIAL] with hexadecimal ids, e.g. hidapi:1209:e4a5");
    if (fields.size() > 3)
        return invalid(config_key, url, "too many fields (a serial number cannot contain ':')");
    HidApiUrl out;
    out.url = std::string(url);
    const char* names[2] = {"vendor id", "product id"};
    std::uint16_t ids[2] = {0, 0};
    for (int i = 0; i < 2; ++i) {
        auto v = parse_hex_field(fields[static_cast<std::size_t>(i)], 0xFFFF, config_key);
        if (!v) {
            return invalid(config_key, url,
                           std::string(names[i]) + " \"" + fields[static_cast<std::size_t>(i)] +
                               "\" is not a hexadecimal number up to ffff");
        }
        if (*v == 0) return invalid(config_key, url, std::string(names[i]) + " 0 would match any device");
        ids[i] = static_cast<std::uint16_t>(*v);
    }
    out.vendor_id = ids[0];
    out.product_id = ids[1];
    if (fields.size() == 3) {
        if (fields[2].empty())
            return invalid(config_key, url, "empty serial number (leave out the last ':')");
        out.serial = fields[2];
    }
    return out;
}

}  // namespace emask::drivers
