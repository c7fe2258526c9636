// Modbus requests of the light controller, both sides:
//   master: the exact (function, address, values) writes and reads to issue
//           through libmodbus, and the decode of the register blocks it read;
//   server: the decode of a request PDU and of the values a master wrote,
//           with range errors mapped to Modbus exception codes.
//
// Values are register words; coils are one word per coil, 0 or 1 (libmodbus'
// modbus_write_bit status / tab_bits). Limits follow libmodbus 3.1.6: read
// 125 registers / 2000 bits, write 123 registers / 1968 bits per request.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/modbus/light_channel.hpp"
#include "emask/protocol/modbus/light_state.hpp"
#include "emask/protocol/modbus/register_map.hpp"

namespace emask::protocol::modbus {

enum class ModbusFunction : std::uint8_t {
    kReadCoils = 0x01,
    kReadDiscreteInputs = 0x02,
    kReadHoldingRegisters = 0x03,
    kReadInputRegisters = 0x04,
    kWriteSingleCoil = 0x05,
    kWriteSingleRegister = 0x06,
    kWriteMultipleCoils = 0x0F,
    kWriteMultipleRegisters = 0x10,
    kReadWriteMultipleRegisters = 0x17,  // refused: libmodbus 3.1.6 skips its bound check
};

inline constexpr std::size_t kMaxReadRegisters = 125;
inline constexpr std::size_t kMaxReadBits = 2000;
inline constexpr std::size_t kMaxWriteRegisters = 123;
inline constexpr std::size_t kMaxWriteBits = 1968;

enum class ModbusException : std::uint8_t {
    kIllegalFunction = 0x01,
    kIllegalDataAddress = 0x02,
    kIllegalDataValue = 0x03,
    kServerDeviceFailure = 0x04,
};

// The exception a server replies for a refused request:
//   kUnknownOpcode -> illegal function;
//   kInconsistent  -> illegal data address (address not in the map, range
//                     past 65535, half of a two-register field);
//   kWrongLength, kFieldOutOfRange, others -> illegal data value.
ModbusException exception_for(const DecodeError& error) noexcept;

// ----------------------------------------------------------- master side ---

inline constexpr std::size_t kMaxPlanValues = 8;
inline constexpr std::size_t kMaxPlanWrites = 8;

struct ModbusWrite {
    ModbusFunction function = ModbusFunction::kWriteSingleRegister;
    std::uint16_t address = 0;
    std::uint16_t count = 0;
    std::array<std::uint16_t, kMaxPlanValues> values{};  // [0, count) used; coils 0/1

    std::span<const std::uint16_t> view() const noexcept { return {values.data(), count}; }
    friend bool operator==(const ModbusWrite&, const ModbusWrite&) = default;
};

// Writes to issue in order. Runs of contiguous addresses become one request:
// FC 16 (or FC 15 for coils) for two or more, FC 6 (FC 5) for one. The two
// registers of strobe_width_us are always in the same FC 16, so the
// controller never sees a torn u32.
struct WritePlan {
    std::array<ModbusWrite, kMaxPlanWrites> writes{};
    std::size_t count = 0;

    std::span<const ModbusWrite> view() const noexcept { return {writes.data(), count}; }
};

struct ModbusRead {
    ModbusFunction function = ModbusFunction::kReadHoldingRegisters;
    std::uint16_t address = 0;
    std::uint16_t count = 0;
    friend bool operator==(const ModbusRead&, const ModbusRead&) = default;
};

struct ReadPlan {
    std::array<ModbusRead, kRegisterFieldCount> reads{};
    std::size_t count = 0;

    std::span<const ModbusRead> view() const noexcept { return {reads.data(), count}; }
};

// Sets one channel. Registers are written before an enable and after a
// disable, so a channel never lights with stale settings.
// Errors: validate() errors; kFieldOutOfRange "coax.intensity_permille",
// "photo.strobe_mode", "line.strobe_width_us", "coax.max_duty_permille", ...
Result<WritePlan> plan_channel_write(const RegisterMap& map, LightChannel channel,
                                     const ChannelSettings& settings) noexcept;

// Errors: validate() errors; kFieldOutOfRange "watchdog_timeout_ms".
Result<WritePlan> plan_watchdog_timeout(const RegisterMap& map, std::uint16_t timeout_ms) noexcept;

// The master's heartbeat: write a counter that changes every time.
// Errors: validate() errors.
Result<WritePlan> plan_watchdog_feed(const RegisterMap& map, std::uint16_t counter) noexcept;

// All enable coils off (one FC 15 in the default map).
// Errors: validate() errors.
Result<WritePlan> plan_all_off(const RegisterMap& map) noexcept;

// FC 4 reads covering every input register field (status), and FC 1 + FC 3
// reads covering every coil and holding register field (settings read-back).
// Contiguous fields share a read, split at the libmodbus limits.
// Errors: validate() errors.
Result<ReadPlan> plan_status_read(const RegisterMap& map) noexcept;
Result<ReadPlan> plan_settings_read(const RegisterMap& map) noexcept;

// Values read from one table starting at `address`.
struct RegisterBlock {
    ModbusTable table = ModbusTable::kHoldingRegister;
    std::uint16_t address = 0;
    std::span<const std::uint16_t> values;
};

// Decodes what the plan_*_read() requests returned (any blocks that cover the
// fields will do).
// Errors: validate() errors; kWrongLength naming the field (e.g.
// "RegisterMap.line.fault_flags") when no block covers it; kFieldOutOfRange
// naming the value ("coax.temperature_0p1c", "photo.strobe_mode",
// "line.enable" for a coil other than 0/1, ...); offset = the address.
Result<ControllerStatus> decode_status(const RegisterMap& map,
                                       std::span<const RegisterBlock> blocks) noexcept;
Result<ControllerSettings> decode_settings(const RegisterMap& map,
                                           std::span<const RegisterBlock> blocks) noexcept;

// ----------------------------------------------------------- server side ---

// Applies one write request to a copy of `current`. Every value is checked
// before anything changes; the request is all or nothing.
// Errors: validate() errors; kUnknownOpcode "ModbusRequest.function" (not FC
// 5, 6, 15, 16); kWrongLength "ModbusRequest.count" (0, more than one value
// for FC 5/6, over 1968 coils / 123 registers); kInconsistent
// "ModbusRequest.address" (an address in the range is not a field of the
// table, or the range passes 65535) or naming a two-register field only half
// covered; kFieldOutOfRange naming the value (offset = its address).
Result<ControllerSettings> apply_write(const RegisterMap& map, const ControllerSettings& current,
                                       ModbusFunction function, std::uint16_t address,
                                       std::span<const std::uint16_t> values) noexcept;

// Checks a read request against the map and returns the table it reads.
// Errors: validate() errors; kUnknownOpcode "ModbusRequest.function" (not FC
// 1, 2, 3, 4; FC 0x17 is refused on purpose); kWrongLength
// "ModbusRequest.count" (0 or over 2000 bits / 125 registers); kInconsistent
// "ModbusRequest.address" (an address that is not a field of that table).
Result<ModbusTable> check_read(const RegisterMap& map, ModbusFunction function, std::uint16_t address,
                               std::uint16_t count) noexcept;

// The register / coil image a server publishes (e.g. into a libmodbus
// mapping): one entry per register or coil.
struct RegisterValue {
    ModbusTable table = ModbusTable::kHoldingRegister;
    std::uint16_t address = 0;
    std::uint16_t value = 0;
    friend bool operator==(const RegisterValue&, const RegisterValue&) = default;
};

// 3 coils + 2 watchdog registers + 3 x 5 channel registers.
inline constexpr std::size_t kSettingsValueCount = kLightChannelCount * 6 + 2;
// 3 device registers + 3 x 2 channel registers.
inline constexpr std::size_t kStatusValueCount = kLightChannelCount * 2 + 3;

// Errors: validate() errors; kFieldOutOfRange naming a value out of range.
Result<std::array<RegisterValue, kSettingsValueCount>> encode_settings(
    const RegisterMap& map, const ControllerSettings& settings) noexcept;
Result<std::array<RegisterValue, kStatusValueCount>> encode_status(const RegisterMap& map,
                                                                   const ControllerStatus& status) noexcept;

// ------------------------------------------------------------- PDU codec ---
// The request PDU (function code onwards; libmodbus' modbus_receive() buffer
// after modbus_get_header_length() bytes), big-endian fields:
//   FC 1..4:  fc, address(2), quantity(2)
//   FC 5:     fc, address(2), 0xFF00 on / 0x0000 off
//   FC 6:     fc, address(2), value(2)
//   FC 15:    fc, address(2), quantity(2), byte count, coil bits LSB first
//   FC 16:    fc, address(2), quantity(2), byte count, values(2 each)

struct ReadRequest {
    ModbusFunction function = ModbusFunction::kReadHoldingRegisters;
    std::uint16_t address = 0;
    std::uint16_t count = 0;
    friend bool operator==(const ReadRequest&, const ReadRequest&) = default;
};

struct WriteRequest {
    ModbusFunction function = ModbusFunction::kWriteSingleRegister;
    std::uint16_t address = 0;
    std::uint16_t count = 0;  // values written to the caller's buffer
    friend bool operator==(const WriteRequest&, const WriteRequest&) = default;
};

// Errors: kWrongLength "ModbusPdu" (not 5 bytes); kUnknownOpcode
// "ModbusPdu.function" (not FC 1..4); kWrongLength "ModbusPdu.quantity" (0 or
// over the limit); kInconsistent "ModbusPdu.address" (range past 65535).
Result<ReadRequest> decode_read_pdu(ByteSpan pdu) noexcept;

// Decodes FC 5 / 6 / 15 / 16 into `values` (coils as 0/1; needs up to 1968
// entries for FC 15, 123 for FC 16).
// Errors: kWrongLength "ModbusPdu" (short or long); kUnknownOpcode
// "ModbusPdu.function"; kWrongLength "ModbusPdu.quantity" (0 or over the
// limit, or more than `values` holds); kInconsistent "ModbusPdu.byte_count"
// (byte count does not match the quantity); kFieldOutOfRange
// "ModbusPdu.coil_value" (FC 5 value not 0xFF00 / 0x0000); kBadMagic
// "ModbusPdu.padding" (FC 15 bits past the quantity set); kInconsistent
// "ModbusPdu.address" (range past 65535). Offsets are PDU byte offsets.
Result<WriteRequest> decode_write_pdu(ByteSpan pdu, std::span<std::uint16_t> values) noexcept;

// Encoders, exact inverses; return the PDU length written to `out`.
// Errors: kUnknownOpcode "ModbusPdu.function"; kWrongLength
// "ModbusPdu.quantity"; kInconsistent "ModbusPdu.address"; kFieldOutOfRange
// "ModbusPdu.coil_value" (a coil other than 0/1); kWrongLength "ModbusPdu.out"
// (out too small).
Result<std::size_t> encode_read_pdu(const ReadRequest& request, MutableByteSpan out) noexcept;
Result<std::size_t> encode_write_pdu(ModbusFunction function, std::uint16_t address,
                                     std::span<const std::uint16_t> values, MutableByteSpan out) noexcept;

}  // namespace emask::protocol::modbus
