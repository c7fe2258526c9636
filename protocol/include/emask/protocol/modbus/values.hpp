// Value codecs of the light controller's registers: range checks, the
// two-register u32, temperature scaling, fault bits, firmware version.
//
// Errors name the field given by the caller (a string literal such as
// "photo.intensity_permille"); offset is the register address when known, 0
// otherwise.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "emask/protocol/error.hpp"

namespace emask::protocol::modbus {

// Written by the emask controller firmware into the device id register.
inline constexpr std::uint16_t kEmaskLightDeviceId = 0x4C43;  // "LC"

// ---- permille (intensity, max duty): 0..1000 ----
inline constexpr std::uint16_t kPermilleMax = 1000;

// Errors: kFieldOutOfRange `field` if value > 1000.
Result<std::uint16_t> check_permille(std::uint32_t value, const char* field, std::size_t offset = 0) noexcept;

// ---- u32 over two registers: high word first ----
// Modbus transmits each register big-endian; putting the high word at the
// lower address keeps the whole u32 big-endian on the wire, which is what
// libmodbus' MODBUS_GET_INT32_FROM_INT16 / MODBUS_SET_INT32_TO_INT16 assume.
constexpr std::array<std::uint16_t, 2> split_u32(std::uint32_t value) noexcept {
    return {static_cast<std::uint16_t>(value >> 16), static_cast<std::uint16_t>(value)};
}
constexpr std::uint32_t join_u32(std::uint16_t high, std::uint16_t low) noexcept {
    return (static_cast<std::uint32_t>(high) << 16) | low;
}

// ---- strobe ----
enum class StrobeMode : std::uint16_t {
    kContinuous = 0,      // on while enabled
    kTriggeredPulse = 1,  // rising edge on the trigger input -> one pulse of strobe_width_us
    kGated = 2,           // on while the trigger input is high (width ignored)
};

const char* to_string(StrobeMode mode) noexcept;

// Errors: kFieldOutOfRange `field` for a value other than 0, 1, 2.
Result<StrobeMode> decode_strobe_mode(std::uint16_t value, const char* field,
                                      std::size_t offset = 0) noexcept;

inline constexpr std::uint32_t kStrobeWidthMinUs = 1;
inline constexpr std::uint32_t kStrobeWidthMaxUs = 1'000'000;

// Errors: kFieldOutOfRange `field` if not 1..1'000'000 us.
Result<std::uint32_t> check_strobe_width_us(std::uint32_t width_us, const char* field,
                                            std::size_t offset = 0) noexcept;

// ---- watchdog ----
inline constexpr std::uint16_t kWatchdogOff = 0;
inline constexpr std::uint16_t kWatchdogTimeoutMinMs = 10;
inline constexpr std::uint16_t kWatchdogTimeoutMaxMs = 60000;

// Errors: kFieldOutOfRange `field` unless 0 or 10..60000 ms.
Result<std::uint16_t> check_watchdog_timeout_ms(std::uint32_t timeout_ms, const char* field,
                                                std::size_t offset = 0) noexcept;

// ---- temperature: i16 two's complement, quantum 0.1 degC ----
inline constexpr std::int16_t kTemperatureMin0p1c = -550;  // -55.0 degC
inline constexpr std::int16_t kTemperatureMax0p1c = 1500;  // 150.0 degC

// Register to 0.1 degC. Values outside -55.0..150.0 degC mean a missing or
// broken sensor (controllers commonly report 0x8000) and are refused.
// Errors: kFieldOutOfRange `field`.
Result<std::int16_t> decode_temperature_0p1c(std::uint16_t reg, const char* field,
                                             std::size_t offset = 0) noexcept;

// Errors: kFieldOutOfRange `field` outside -550..1500.
Result<std::uint16_t> encode_temperature_0p1c(std::int16_t temperature_0p1c, const char* field,
                                              std::size_t offset = 0) noexcept;

constexpr double temperature_0p1c_to_celsius(std::int16_t t) noexcept {
    return static_cast<double>(t) / 10.0;
}

// ---- fault flags ----
// Unknown bits are kept, not refused: a newer controller may add flags, and a
// master must still see them (treat any unknown bit as a fault).
namespace channel_fault {
inline constexpr std::uint16_t kOverTemperature = 1U << 0;
inline constexpr std::uint16_t kLedOpen = 1U << 1;
inline constexpr std::uint16_t kLedShort = 1U << 2;
inline constexpr std::uint16_t kOverCurrent = 1U << 3;
inline constexpr std::uint16_t kKnown = 0x000F;
}  // namespace channel_fault

namespace device_fault {
inline constexpr std::uint16_t kSupplyUnderVoltage = 1U << 0;
inline constexpr std::uint16_t kWatchdogExpired = 1U << 1;
inline constexpr std::uint16_t kSupplyOverVoltage = 1U << 2;
inline constexpr std::uint16_t kConfigInvalid = 1U << 3;  // settings checksum failed at boot, defaults loaded
inline constexpr std::uint16_t kKnown = 0x000F;
}  // namespace device_fault

struct ChannelFaults {
    bool over_temperature = false;
    bool led_open = false;
    bool led_short = false;
    bool over_current = false;
    std::uint16_t unknown_bits = 0;  // bits outside channel_fault::kKnown

    bool any() const noexcept {
        return over_temperature || led_open || led_short || over_current || unknown_bits;
    }
    friend bool operator==(const ChannelFaults&, const ChannelFaults&) = default;
};

struct DeviceFaults {
    bool supply_under_voltage = false;
    bool watchdog_expired = false;
    bool supply_over_voltage = false;
    bool config_invalid = false;
    std::uint16_t unknown_bits = 0;  // bits outside device_fault::kKnown

    bool any() const noexcept {
        return supply_under_voltage || watchdog_expired || supply_over_voltage || config_invalid ||
               unknown_bits;
    }
    friend bool operator==(const DeviceFaults&, const DeviceFaults&) = default;
};

ChannelFaults decode_channel_faults(std::uint16_t reg) noexcept;
std::uint16_t encode_channel_faults(const ChannelFaults& faults) noexcept;  // unknown_bits are ORed in
DeviceFaults decode_device_faults(std::uint16_t reg) noexcept;
std::uint16_t encode_device_faults(const DeviceFaults& faults) noexcept;

// ---- firmware version: major in the high byte, minor in the low byte ----
struct FirmwareVersion {
    std::uint8_t major = 0;
    std::uint8_t minor = 0;
    friend bool operator==(const FirmwareVersion&, const FirmwareVersion&) = default;
};

constexpr FirmwareVersion decode_firmware_version(std::uint16_t reg) noexcept {
    return {static_cast<std::uint8_t>(reg >> 8), static_cast<std::uint8_t>(reg)};
}
constexpr std::uint16_t encode_firmware_version(FirmwareVersion v) noexcept {
    return static_cast<std::uint16_t>((v.major << 8) | v.minor);
}

}  // namespace emask::protocol::modbus
