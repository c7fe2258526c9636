#include "emask/drivers/can_bus.hpp"

#include <cstdio>
#include <cstring>
#include <string>

#include "emask/drivers/device_url.hpp"
#include "emask/drivers/socketcan.hpp"
#include "simcan_bus.hpp"

namespace emask::drivers {
namespace {

Status invalid_frame(const char* why, std::uint32_t id) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "CAN frame 0x%08x: %s", id, why);
    return Status(StatusCode::kInvalidArgument, buf);
}

}  // namespace

Status validate_can_frame(const CanFrame& frame) {
    const std::uint32_t id = frame.can_id;
    if (id & kCanErrFlag) return invalid_frame("error frames cannot be sent", id);
    if (id & kCanEffFlag) {
        if ((id & ~(kCanEffFlag | kCanRtrFlag)) > kCanEffMask) return invalid_frame("id exceeds 29 bits", id);
    } else if ((id & ~kCanRtrFlag) > kCanSffMask) {
        return invalid_frame("id exceeds 11 bits (set the extended flag for 29-bit ids)", id);
    }
    if (frame.len > 8) return invalid_frame("more than 8 data bytes (CAN FD is not supported)", id);
    return Status::ok();
}

Expected<CanFrame> make_can_frame(std::uint32_t id, std::span<const std::uint8_t> data) {
    CanFrame f{};
    f.can_id = id;
    if (data.size() > 8) return invalid_frame("more than 8 data bytes (CAN FD is not supported)", id);
    f.len = static_cast<std::uint8_t>(data.size());
    if (!data.empty()) std::memcpy(f.data.data(), data.data(), data.size());
    if (Status s = validate_can_frame(f); !s) return s;
    return f;
}

Expected<std::unique_ptr<CanBus>> open_can_bus(std::string_view url, std::string_view config_key) {
    auto parsed = parse_device_url(url, config_key);
    if (!parsed) return parsed.status();
    if (parsed->scheme == "socketcan") return open_socketcan_bus(*parsed, config_key);
    if (parsed->scheme == "simcan") return open_simcan_bus(*parsed, config_key);
    return Status(StatusCode::kInvalidArgument, std::string(config_key) + " = \"" + std::string(url) +
                                                    "\": unknown CAN backend \"" + parsed->scheme +
                                                    "\" (expected socketcan:IFACE or simcan:PATH)");
}

}  // namespace emask::drivers
