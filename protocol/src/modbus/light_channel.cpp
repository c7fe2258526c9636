#include "emask/protocol/modbus/light_channel.hpp"

namespace emask::protocol::modbus {

const char* to_string(LightChannel channel) noexcept {
    switch (channel) {
        case LightChannel::kCoax: return "coax";
        case LightChannel::kPhoto: return "photo";
        case LightChannel::kLine: return "line";
    }
    return "unknown";
}

Result<LightChannel> parse_light_channel(std::string_view name) noexcept {
    for (LightChannel c : kAllLightChannels) {
        if (name == to_string(c)) return c;
    }
    return fail(ErrorCode::kFieldOutOfRange, "LightChannel", 0);
}

}  // namespace emask::protocol::modbus
