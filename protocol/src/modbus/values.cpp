#include "emask/protocol/modbus/values.hpp"

namespace emask::protocol::modbus {

Result<std::uint16_t> check_permille(std::uint32_t value, const char* field, std::size_t offset) noexcept {
    if (value > kPermilleMax) return fail(ErrorCode::kFieldOutOfRange, field, offset);
    return static_cast<std::uint16_t>(value);
}

const char* to_string(StrobeMode mode) noexcept {
    switch (mode) {
        case StrobeMode::kContinuous: return "continuous";
        case StrobeMode::kTriggeredPulse: return "triggered-pulse";
        case StrobeMode::kGated: return "gated";
    }
    return "unknown";
}

Result<StrobeMode> decode_strobe_mode(std::uint16_t value, const char* field, std::size_t offset) noexcept {
    switch (static_cast<StrobeMode>(value)) {
        case StrobeMode::kContinuous:
        case StrobeMode::kTriggeredPulse:
        case StrobeMode::kGated: return static_cast<StrobeMode>(value);
    }
    return fail(ErrorCode::kFieldOutOfRange, field, offset);
}

Result<std::uint32_t> check_strobe_width_us(std::uint32_t width_us, const char* field,
                                            std::size_t offset) noexcept {
    if (width_us < kStrobeWidthMinUs || width_us > kStrobeWidthMaxUs) {
        return fail(ErrorCode::kFieldOutOfRange, field, offset);
    }
    return width_us;
}

Result<std::uint16_t> check_watchdog_timeout_ms(std::uint32_t timeout_ms, const char* field,
                                                std::size_t offset) noexcept {
    if (timeout_ms != kWatchdogOff &&
        (timeout_ms < kWatchdogTimeoutMinMs || timeout_ms > kWatchdogTimeoutMaxMs)) {
        return fail(ErrorCode::kFieldOutOfRange, field, offset);
    }
    return static_cast<std::uint16_t>(timeout_ms);
}

Result<std::int16_t> decode_temperature_0p1c(std::uint16_t reg, const char* field,
                                             std::size_t offset) noexcept {
    const auto t = static_cast<std::int16_t>(reg);
    if (t < kTemperatureMin0p1c || t > kTemperatureMax0p1c)
        return fail(ErrorCode::kFieldOutOfRange, field, offset);
    return t;
}

Result<std::uint16_t> encode_temperature_0p1c(std::int16_t temperature_0p1c, const char* field,
                                              std::size_t offset) noexcept {
    if (temperature_0p1c < kTemperatureMin0p1c || temperature_0p1c > kTemperatureMax0p1c) {
        return fail(ErrorCode::kFieldOutOfRange, field, offset);
    }
    return static_cast<std::uint16_t>(temperature_0p1c);
}

ChannelFaults decode_channel_faults(std::uint16_t reg) noexcept {
    ChannelFaults f;
    f.over_temperature = (reg & channel_fault::kOverTemperature) != 0;
    f.led_open = (reg & channel_fault::kLedOpen) != 0;
    f.led_short = (reg & channel_fault::kLedShort) != 0;
    f.over_current = (reg & channel_fault::kOverCurrent) != 0;
    f.unknown_bits = static_cast<std::uint16_t>(reg & ~channel_fault::kKnown);
    return f;
}

std::uint16_t encode_channel_faults(const ChannelFaults& f) noexcept {
    std::uint16_t reg = f.unknown_bits;
    if (f.over_temperature) reg |= channel_fault::kOverTemperature;
    if (f.led_open) reg |= channel_fault::kLedOpen;
    if (f.led_short) reg |= channel_fault::kLedShort;
    if (f.over_current) reg |= channel_fault::kOverCurrent;
    return reg;
}

DeviceFaults decode_device_faults(std::uint16_t reg) noexcept {
    DeviceFaults f;
    f.supply_under_voltage = (reg & device_fault::kSupplyUnderVoltage) != 0;
    f.watchdog_expired = (reg & device_fault::kWatchdogExpired) != 0;
    f.supply_over_voltage = (reg & device_fault::kSupplyOverVoltage) != 0;
    f.config_invalid = (reg & device_fault::kConfigInvalid) != 0;
    f.unknown_bits = static_cast<std::uint16_t>(reg & ~device_fault::kKnown);
    return f;
}

std::uint16_t encode_device_faults(const DeviceFaults& f) noexcept {
    std::uint16_t reg = f.unknown_bits;
    if (f.supply_under_voltage) reg |= device_fault::kSupplyUnderVoltage;
    if (f.watchdog_expired) reg |= device_fault::kWatchdogExpired;
    if (f.supply_over_voltage) reg |= device_fault::kSupplyOverVoltage;
    if (f.config_invalid) reg |= device_fault::kConfigInvalid;
    return reg;
}

}  // namespace emask::protocol::modbus
