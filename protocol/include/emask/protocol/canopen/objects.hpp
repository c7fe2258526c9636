// Object dictionary indices the emask master uses on the turntable drive
// (CiA 301 communication objects, CiA 402 drive profile objects). Types are
// the CANopen data types; the documented table is docs/protocol-canopen.md.
#pragma once

#include <cstdint>

namespace emask::protocol::canopen::od {

// CiA 301 communication profile.
inline constexpr std::uint16_t kDeviceType = 0x1000;                // u32, 402 drives: 0x00020192
inline constexpr std::uint16_t kErrorRegister = 0x1001;             // u8, see emcy.hpp error_register
inline constexpr std::uint16_t kPreDefinedErrorField = 0x1003;      // u32 array, EMCY history
inline constexpr std::uint16_t kSyncCobId = 0x1005;                 // u32, default 0x80
inline constexpr std::uint16_t kCommunicationCyclePeriod = 0x1006;  // u32, SYNC period in us
inline constexpr std::uint16_t kConsumerHeartbeatTime = 0x1016;     // u32 array, node << 16 | ms
inline constexpr std::uint16_t kProducerHeartbeatTime = 0x1017;     // u16, ms (0 = off)
inline constexpr std::uint16_t kIdentity = 0x1018;                  // record, see identity_sub
inline constexpr std::uint16_t kSyncCounterOverflow = 0x1019;       // u8, 0 = no counter byte
inline constexpr std::uint16_t kRpdoCommunication = 0x1400;         // + n-1, record, see pdo.hpp
inline constexpr std::uint16_t kRpdoMapping = 0x1600;               // + n-1, u8 count + u32 entries
inline constexpr std::uint16_t kTpdoCommunication = 0x1800;         // + n-1
inline constexpr std::uint16_t kTpdoMapping = 0x1A00;               // + n-1

namespace identity_sub {
inline constexpr std::uint8_t kVendorId = 1;        // u32
inline constexpr std::uint8_t kProductCode = 2;     // u32
inline constexpr std::uint8_t kRevisionNumber = 3;  // u32
inline constexpr std::uint8_t kSerialNumber = 4;    // u32
}  // namespace identity_sub

namespace pdo_comm_sub {
inline constexpr std::uint8_t kCobId = 1;             // u32, bit 31 invalid, bit 30 no RTR
inline constexpr std::uint8_t kTransmissionType = 2;  // u8
inline constexpr std::uint8_t kInhibitTime = 3;       // u16, 100 us (TPDO only)
inline constexpr std::uint8_t kEventTimer = 5;        // u16, ms
}  // namespace pdo_comm_sub

// CiA 402 drive profile.
inline constexpr std::uint16_t kErrorCode = 0x603F;                  // u16, last drive error
inline constexpr std::uint16_t kControlword = 0x6040;                // u16
inline constexpr std::uint16_t kStatusword = 0x6041;                 // u16
inline constexpr std::uint16_t kQuickStopOptionCode = 0x605A;        // i16
inline constexpr std::uint16_t kModesOfOperation = 0x6060;           // i8
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;    // i8
inline constexpr std::uint16_t kPositionActualValue = 0x6064;        // i32, counts
inline constexpr std::uint16_t kVelocityActualValue = 0x606C;        // i32, counts/s
inline constexpr std::uint16_t kTargetPosition = 0x607A;             // i32, counts
inline constexpr std::uint16_t kProfileVelocity = 0x6081;            // u32, counts/s
inline constexpr std::uint16_t kProfileAcceleration = 0x6083;        // u32, counts/s^2
inline constexpr std::uint16_t kProfileDeceleration = 0x6084;        // u32, counts/s^2
inline constexpr std::uint16_t kPositionEncoderResolution = 0x608F;  // :1 increments, :2 motor revs (u32)
inline constexpr std::uint16_t kHomingMethod = 0x6098;               // i8
inline constexpr std::uint16_t kHomingSpeeds = 0x6099;               // :1 switch search, :2 zero search (u32)
inline constexpr std::uint16_t kHomingAcceleration = 0x609A;         // u32, counts/s^2
inline constexpr std::uint16_t kTargetVelocity = 0x60FF;             // i32, counts/s
inline constexpr std::uint16_t kSupportedDriveModes = 0x6502;        // u32, see cia402.hpp

namespace homing_speeds_sub {
inline constexpr std::uint8_t kSwitchSearch = 1;
inline constexpr std::uint8_t kZeroSearch = 2;
}  // namespace homing_speeds_sub

}  // namespace emask::protocol::canopen::od
