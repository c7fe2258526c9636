// The board's light limits applied to every light setting emaskd writes to
// the light controller (docs/firmware-state.md "Light limits"). The coaxial
// light shines into a performer's eyes: the limits are enforced here whatever
// the host asks, and the controller's own duty guard is always armed as a
// second line of defence. Pure: no I/O.
#pragma once

#include <optional>
#include <string>

#include "emask/firmware/board_config.hpp"
#include "emask/protocol/hid/command.hpp"
#include "emask/protocol/modbus/light_channel.hpp"
#include "emask/protocol/modbus/light_state.hpp"

namespace emask::firmware::daemon {

struct LimitedLight {
    protocol::modbus::ChannelSettings settings;  // what to write to the controller
    bool limited = false;                        // a value was clamped (the daemon replies kLimited)
    std::string
        note;  // e.g. "coax intensity 900 -> 600 permille (limits.max_intensity_permille)"; "" if not limited
};

// protocol::hid::LightChannel kCoax/kPhoto/kLine -> the same protocol::modbus::LightChannel.
protocol::modbus::LightChannel to_modbus_channel(protocol::hid::LightChannel channel) noexcept;

// Turns a host SetLight into controller settings inside the board limits:
//  - intensity <= limits.max_intensity_permille[channel] (and <= 1000)
//  - hid StrobeMode kNone -> modbus kContinuous; kStrobe -> kTriggeredPulse;
//    kContinuous (on for the whole exposure) -> kGated
//  - settings.max_duty_permille is always limits.max_strobe_duty_permille
//  - strobe width (kStrobe): clamped to <= exposure_us when given, and to <= duty limit x
//    frame_period_us when given; width 0 (refused by the decoder) -> 1 us, limited. Never below
//    1 us nor above 1 s (the controller's register range). Other modes: the unused width
//    register is left at a valid default.
//  - kGated with exposure/frame_period above the duty limit: limited with a note (the
//    controller's duty guard caps the on-time).
// Several clamps: their notes joined by "; ". Never fails.
LimitedLight limit_light(const protocol::hid::SetLight& request, const BoardLimits& limits,
                         std::optional<std::uint32_t> frame_period_us,
                         std::optional<std::uint32_t> exposure_us);

// The same limits applied to settings the daemon itself chooses (scan photo light, tracking coax
// strobe). `wanted.max_duty_permille` is replaced by the limit; a width outside 1 us..1 s is
// brought into range (limited only in kTriggeredPulse, where the width matters).
LimitedLight limit_settings(protocol::modbus::LightChannel channel, protocol::modbus::ChannelSettings wanted,
                            const BoardLimits& limits, std::optional<std::uint32_t> frame_period_us,
                            std::optional<std::uint32_t> exposure_us);

}  // namespace emask::firmware::daemon
