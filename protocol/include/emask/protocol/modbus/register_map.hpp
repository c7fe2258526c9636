// The light controller's Modbus register map as data.
//
// Addresses are 0-based PDU addresses, as libmodbus takes them (holding
// register 0 is "40001" in Modicon notation). default_map() is the emask
// controller's layout (docs/protocol-modbus.md); a board config may re-address
// every field to fit a real controller, and validate() refuses maps whose
// fields overlap or fall outside the 16-bit address space.
//
// Tables (each has its own address space):
//   coils             per channel enable                       FC 1 / 5 / 15
//   holding registers per channel intensity, strobe mode,      FC 3 / 6 / 16
//                     strobe width (2 registers), max duty;
//                     watchdog timeout, watchdog feed
//   input registers   device id, firmware version, device      FC 4
//                     faults; per channel temperature, faults
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "emask/protocol/error.hpp"
#include "emask/protocol/modbus/light_channel.hpp"

namespace emask::protocol::modbus {

enum class ModbusTable : std::uint8_t {
    kCoil,
    kDiscreteInput,
    kInputRegister,
    kHoldingRegister,
};

const char* to_string(ModbusTable table) noexcept;

// Per-channel addresses. u32 so that a board-config loader can store what it
// read and let validate() name the field that does not fit 0..65535.
struct ChannelAddresses {
    std::uint32_t enable = 0;              // coil: 1 = on
    std::uint32_t intensity_permille = 0;  // holding: 0..1000
    std::uint32_t strobe_mode = 0;         // holding: StrobeMode
    std::uint32_t strobe_width_us = 0;     // holding x2: high word here, low word at +1
    std::uint32_t max_duty_permille = 0;   // holding: 0..1000
    std::uint32_t temperature_0p1c = 0;    // input: i16, 0.1 degC
    std::uint32_t fault_flags = 0;         // input: ChannelFaults bits

    friend bool operator==(const ChannelAddresses&, const ChannelAddresses&) = default;
};

struct RegisterMap {
    std::array<ChannelAddresses, kLightChannelCount> channels{};
    std::uint32_t watchdog_timeout_ms = 0;  // holding: 0 = off, else 10..60000
    std::uint32_t watchdog_feed = 0;        // holding: master writes a changing counter
    std::uint32_t device_id = 0;            // input
    std::uint32_t firmware_version = 0;     // input: major << 8 | minor
    std::uint32_t device_fault_flags = 0;   // input: DeviceFaults bits

    const ChannelAddresses& channel(LightChannel c) const noexcept { return channels[index_of(c)]; }
    ChannelAddresses& channel(LightChannel c) noexcept { return channels[index_of(c)]; }

    friend bool operator==(const RegisterMap&, const RegisterMap&) = default;
};

// The emask light controller layout (contiguous, so one read per table):
//   coils:    coax 0, photo 1, line 2
//   holding:  0 watchdog_timeout_ms, 1 watchdog_feed,
//             coax 2..6, photo 7..11, line 12..16, each
//             +0 intensity, +1 strobe mode, +2/+3 strobe width hi/lo, +4 max duty
//   input:    0 device id, 1 firmware version, 2 device faults,
//             coax 3/4, photo 5/6, line 7/8 (temperature / faults)
RegisterMap default_map() noexcept;

// Every field of a map, one entry per field (a 2-register field is one entry
// of width 2), in a fixed order: per channel (coax, photo, line) enable,
// intensity, strobe mode, strobe width, max duty, temperature, faults; then
// watchdog timeout, watchdog feed, device id, firmware version, device faults.
enum class FieldKind : std::uint8_t {
    kEnable,
    kIntensity,
    kStrobeMode,
    kStrobeWidth,
    kMaxDuty,
    kTemperature,
    kChannelFaults,
    kWatchdogTimeout,
    kWatchdogFeed,
    kDeviceId,
    kFirmwareVersion,
    kDeviceFaults,
};

struct RegisterField {
    FieldKind kind = FieldKind::kEnable;
    LightChannel channel = LightChannel::kCoax;  // per-channel kinds only
    ModbusTable table = ModbusTable::kCoil;
    std::uint32_t address = 0;
    std::uint8_t width = 1;  // registers (or coils) occupied
    const char* name = "";   // "RegisterMap.photo.strobe_width_us", a string literal
};

inline constexpr std::size_t kChannelFieldCount = 7;
inline constexpr std::size_t kDeviceFieldCount = 5;
inline constexpr std::size_t kRegisterFieldCount =
    kLightChannelCount * kChannelFieldCount + kDeviceFieldCount;

using RegisterFields = std::array<RegisterField, kRegisterFieldCount>;

RegisterFields register_fields(const RegisterMap& map) noexcept;

// Returns the map unchanged if every field fits and no two fields of a table
// share an address.
// Errors: kFieldOutOfRange naming the field (e.g.
// "RegisterMap.line.strobe_width_us") if address + width - 1 > 65535, offset =
// the address (truncated to size_t); kInconsistent naming the later field of
// an overlapping pair (in register_fields() order), offset = the shared
// address.
Result<RegisterMap> validate(const RegisterMap& map) noexcept;

}  // namespace emask::protocol::modbus
