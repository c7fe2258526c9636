// SDO abort codes (CiA 301), carried little-endian in bytes 4..7 of an abort
// frame. The enum's underlying type holds any 32-bit value, so a code not
// listed here still round-trips.
#pragma once

#include <cstdint>

namespace emask::protocol::canopen {

enum class SdoAbortCode : std::uint32_t {
    kNone = 0x00000000,                   // not an abort: "success" in ObjectDictionary results
    kToggleBit = 0x05030000,              // toggle bit not alternated
    kTimeout = 0x05040000,                // SDO protocol timed out
    kInvalidCommand = 0x05040001,         // client/server command specifier not valid or unknown
    kOutOfMemory = 0x05040005,            // out of memory
    kUnsupportedAccess = 0x06010000,      // unsupported access to an object
    kWriteOnly = 0x06010001,              // attempt to read a write-only object
    kReadOnly = 0x06010002,               // attempt to write a read-only object
    kObjectDoesNotExist = 0x06020000,     // object does not exist in the dictionary
    kNotMappable = 0x06040041,            // object cannot be mapped to the PDO
    kMappingTooLong = 0x06040042,         // number and length of mapped objects exceed the PDO length
    kParameterIncompatible = 0x06040043,  // general parameter incompatibility
    kDeviceIncompatible = 0x06040047,     // general internal incompatibility in the device
    kHardwareError = 0x06060000,          // access failed due to hardware error
    kLengthMismatch = 0x06070010,  // data type does not match, length of service parameter does not match
    kLengthTooHigh = 0x06070012,   // data type does not match, length too high
    kLengthTooLow = 0x06070013,    // data type does not match, length too low
    kNoSubIndex = 0x06090011,      // sub-index does not exist
    kValueInvalid = 0x06090030,    // invalid value for parameter (download only)
    kValueTooHigh = 0x06090031,    // value of parameter written too high
    kValueTooLow = 0x06090032,     // value of parameter written too low
    kGeneral = 0x08000000,         // general error
    kCannotStore = 0x08000020,     // data cannot be transferred or stored to the application
    kLocalControl = 0x08000021,    // ... because of local control
    kDeviceState = 0x08000022,     // ... because of the present device state
};

// Human-readable text for log lines ("toggle bit not alternated"), or
// "unknown abort code" for a value not listed above.
const char* to_string(SdoAbortCode code) noexcept;

constexpr std::uint32_t to_u32(SdoAbortCode code) noexcept { return static_cast<std::uint32_t>(code); }

}  // namespace emask::protocol::canopen
