// Emergency (EMCY, COB-ID 0x080 + node), always 8 bytes:
//   [0..1] error code (u16 LE)   [2] error register (object 0x1001)
//   [3..7] manufacturer-specific bytes
// Error code 0x0000 ("error reset / no error") is sent when the last error
// clears.
#pragma once

#include <array>
#include <cstdint>

#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

// Common EMCY error codes (CiA 301). The high byte is the error class; drives
// add their own low bytes (e.g. 0x2310 continuous over-current).
namespace emcy_code {
inline constexpr std::uint16_t kErrorReset = 0x0000;  // no error / error cleared
inline constexpr std::uint16_t kGeneric = 0x1000;
inline constexpr std::uint16_t kCurrent = 0x2000;
inline constexpr std::uint16_t kVoltage = 0x3000;
inline constexpr std::uint16_t kTemperature = 0x4000;
inline constexpr std::uint16_t kDeviceHardware = 0x5000;
inline constexpr std::uint16_t kDeviceSoftware = 0x6000;
inline constexpr std::uint16_t kAdditionalModules = 0x7000;
inline constexpr std::uint16_t kMonitoring = 0x8000;
inline constexpr std::uint16_t kCommunication = 0x8100;
inline constexpr std::uint16_t kCanOverrun = 0x8110;       // CAN overrun, objects lost
inline constexpr std::uint16_t kCanErrorPassive = 0x8120;  // CAN controller error passive
inline constexpr std::uint16_t kHeartbeatError = 0x8130;   // life guard / heartbeat consumer timeout
inline constexpr std::uint16_t kBusOffRecovered = 0x8140;  // recovered from bus-off
inline constexpr std::uint16_t kCanIdCollision = 0x8150;
inline constexpr std::uint16_t kProtocolError = 0x8200;
inline constexpr std::uint16_t kPdoLength = 0x8210;  // PDO not processed: length error
inline constexpr std::uint16_t kPdoLengthExceeded = 0x8220;
inline constexpr std::uint16_t kExternal = 0x9000;
inline constexpr std::uint16_t kAdditionalFunctions = 0xF000;
inline constexpr std::uint16_t kDeviceSpecific = 0xFF00;
}  // namespace emcy_code

// Error register (object 0x1001, also byte 2 of every EMCY) bits.
namespace error_register {
inline constexpr std::uint8_t kGeneric = 0x01;  // set whenever any error is present
inline constexpr std::uint8_t kCurrent = 0x02;
inline constexpr std::uint8_t kVoltage = 0x04;
inline constexpr std::uint8_t kTemperature = 0x08;
inline constexpr std::uint8_t kCommunication = 0x10;
inline constexpr std::uint8_t kDeviceProfile = 0x20;
inline constexpr std::uint8_t kReserved = 0x40;
inline constexpr std::uint8_t kManufacturer = 0x80;
}  // namespace error_register

struct Emcy {
    std::uint8_t node = 1;                        // 1..127
    std::uint16_t code = emcy_code::kErrorReset;  // see emcy_code
    std::uint8_t error_register = 0;              // see error_register
    std::array<std::uint8_t, 5> manufacturer{};   // vendor-specific, opaque

    friend bool operator==(const Emcy&, const Emcy&) = default;
};

// Errors: kFieldOutOfRange "Emcy.node" (not 1..127).
Result<CanFrame> encode_emcy(const Emcy& emcy) noexcept;

// Errors: check_frame() errors; kFieldOutOfRange "Emcy.cob_id" (id not
// 0x081..0x0FF); kWrongLength "Emcy.len" (len != 8).
Result<Emcy> decode_emcy(const CanFrame& frame) noexcept;

}  // namespace emask::protocol::canopen
