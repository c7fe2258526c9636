// Board light limits applied to controller settings (docs/firmware-state.md
// "Light limits").
#include "daemon/state/light_limits.hpp"

#include <algorithm>
#include <cstdint>
#include <string>

#include "emask/protocol/modbus/values.hpp"

namespace emask::firmware::daemon {

namespace {

namespace modbus = protocol::modbus;

void add_note(LimitedLight& out, const std::string& note) {
    out.limited = true;
    if (!out.note.empty()) out.note += "; ";
    out.note += note;
}

std::string channel_name(modbus::LightChannel channel) { return modbus::to_string(channel); }

// The longest pulse the duty limit allows in one frame period.
std::uint32_t duty_limited_width_us(std::uint16_t duty_permille, std::uint32_t frame_period_us) noexcept {
    return static_cast<std::uint32_t>(static_cast<std::uint64_t>(duty_permille) * frame_period_us / 1000U);
}

void limit_pulse_width(modbus::LightChannel channel, const BoardLimits& limits,
                       std::optional<std::uint32_t> frame_period_us, std::optional<std::uint32_t> exposure_us,
                       LimitedLight& out) {
    const std::string name = channel_name(channel);
    std::uint32_t& width = out.settings.strobe_width_us;
    if (width < modbus::kStrobeWidthMinUs) {
        add_note(out, name + " strobe width 0 -> 1 us (minimum)");
        width = modbus::kStrobeWidthMinUs;
    }
    if (width > modbus::kStrobeWidthMaxUs) {
        add_note(out, name + " strobe width " + std::to_string(width) + " -> " +
                          std::to_string(modbus::kStrobeWidthMaxUs) + " us (controller maximum)");
        width = modbus::kStrobeWidthMaxUs;
    }
    if (exposure_us && width > *exposure_us) {
        const std::uint32_t to = std::max(*exposure_us, modbus::kStrobeWidthMinUs);
        add_note(out, name + " strobe width " + std::to_string(width) + " -> " + std::to_string(to) +
                          " us (exposure_us)");
        width = to;
    }
    if (frame_period_us && *frame_period_us > 0) {
        const std::uint32_t max_on = duty_limited_width_us(limits.max_strobe_duty_permille, *frame_period_us);
        if (width > max_on) {
            // A pulse must stay possible; the controller's duty guard is the backstop below 1 us.
            const std::uint32_t to = std::max(max_on, modbus::kStrobeWidthMinUs);
            if (to < width) {
                add_note(out, name + " strobe width " + std::to_string(width) + " -> " + std::to_string(to) +
                                  " us (limits.max_strobe_duty_permille " +
                                  std::to_string(limits.max_strobe_duty_permille) + " x frame period " +
                                  std::to_string(*frame_period_us) + " us)");
                width = to;
            }
        }
    }
}

void check_gated_duty(modbus::LightChannel channel, const BoardLimits& limits,
                      std::optional<std::uint32_t> frame_period_us, std::optional<std::uint32_t> exposure_us,
                      LimitedLight& out) {
    if (!frame_period_us || !exposure_us || *frame_period_us == 0) return;
    // Compare exposure/period > duty/1000 without rounding.
    const std::uint64_t on = static_cast<std::uint64_t>(*exposure_us) * 1000U;
    const std::uint64_t allowed =
        static_cast<std::uint64_t>(limits.max_strobe_duty_permille) * *frame_period_us;
    if (on <= allowed) return;
    add_note(out, channel_name(channel) + " gated duty " + std::to_string(on / *frame_period_us) + " > " +
                      std::to_string(limits.max_strobe_duty_permille) +
                      " permille (limits.max_strobe_duty_permille): exposure " +
                      std::to_string(*exposure_us) + " us of frame period " +
                      std::to_string(*frame_period_us) + " us, capped by the controller's duty guard");
}

modbus::StrobeMode to_modbus_mode(protocol::hid::StrobeMode mode) noexcept {
    switch (mode) {
        case protocol::hid::StrobeMode::kNone: return modbus::StrobeMode::kContinuous;
        case protocol::hid::StrobeMode::kStrobe: return modbus::StrobeMode::kTriggeredPulse;
        case protocol::hid::StrobeMode::kContinuous: return modbus::StrobeMode::kGated;
    }
    // Out-of-enum values cannot pass the decoder; steady light is the mode that
    // needs no camera synchronisation, and intensity is limited anyway.
    return modbus::StrobeMode::kContinuous;
}

}  // namespace

modbus::LightChannel to_modbus_channel(protocol::hid::LightChannel channel) noexcept {
    switch (channel) {
        case protocol::hid::LightChannel::kCoax: return modbus::LightChannel::kCoax;
        case protocol::hid::LightChannel::kPhoto: return modbus::LightChannel::kPhoto;
        case protocol::hid::LightChannel::kLine: return modbus::LightChannel::kLine;
    }
    return modbus::LightChannel::kCoax;  // unreachable after the decoder; coax has the strictest limit
}

LimitedLight limit_settings(modbus::LightChannel channel, modbus::ChannelSettings wanted,
                            const BoardLimits& limits, std::optional<std::uint32_t> frame_period_us,
                            std::optional<std::uint32_t> exposure_us) {
    LimitedLight out;
    out.settings = wanted;
    out.settings.max_duty_permille = std::min(limits.max_strobe_duty_permille, modbus::kPermilleMax);

    const std::size_t index = modbus::index_of(channel);
    // An out-of-range channel gets no light at all rather than an unchecked one.
    const std::uint16_t channel_limit = index < limits.max_intensity_permille.size()
                                            ? limits.max_intensity_permille[index]
                                            : std::uint16_t{0};
    const std::uint16_t max_intensity = std::min(channel_limit, modbus::kPermilleMax);
    if (out.settings.intensity_permille > max_intensity) {
        add_note(out, channel_name(channel) + " intensity " +
                          std::to_string(out.settings.intensity_permille) + " -> " +
                          std::to_string(max_intensity) + " permille (limits.max_intensity_permille)");
        out.settings.intensity_permille = max_intensity;
    }

    switch (out.settings.strobe_mode) {
        case modbus::StrobeMode::kTriggeredPulse:
            limit_pulse_width(channel, limits, frame_period_us, exposure_us, out);
            break;
        case modbus::StrobeMode::kGated:
            check_gated_duty(channel, limits, frame_period_us, exposure_us, out);
            [[fallthrough]];
        case modbus::StrobeMode::kContinuous:
            // The width register is unused in these modes but must still hold a value the
            // controller accepts.
            out.settings.strobe_width_us = std::clamp(out.settings.strobe_width_us, modbus::kStrobeWidthMinUs,
                                                      modbus::kStrobeWidthMaxUs);
            break;
    }
    return out;
}

LimitedLight limit_light(const protocol::hid::SetLight& request, const BoardLimits& limits,
                         std::optional<std::uint32_t> frame_period_us,
                         std::optional<std::uint32_t> exposure_us) {
    modbus::ChannelSettings wanted;  // keeps the default (valid) width for the non-pulse modes
    wanted.enabled = request.enable;
    wanted.intensity_permille = request.intensity_permille;
    wanted.strobe_mode = to_modbus_mode(request.strobe_mode);
    if (request.strobe_mode == protocol::hid::StrobeMode::kStrobe)
        wanted.strobe_width_us = request.strobe_width_us;
    return limit_settings(to_modbus_channel(request.channel), wanted, limits, frame_period_us, exposure_us);
}

}  // namespace emask::firmware::daemon
