#include "emask/protocol/canopen/sdo_abort.hpp"

namespace emask::protocol::canopen {

const char* to_string(SdoAbortCode code) noexcept {
    switch (code) {
        case SdoAbortCode::kNone: return "no abort";
        case SdoAbortCode::kToggleBit: return "toggle bit not alternated";
        case SdoAbortCode::kTimeout: return "SDO protocol timed out";
        case SdoAbortCode::kInvalidCommand: return "command specifier not valid or unknown";
        case SdoAbortCode::kOutOfMemory: return "out of memory";
        case SdoAbortCode::kUnsupportedAccess: return "unsupported access to an object";
        case SdoAbortCode::kWriteOnly: return "attempt to read a write-only object";
        case SdoAbortCode::kReadOnly: return "attempt to write a read-only object";
        case SdoAbortCode::kObjectDoesNotExist: return "object does not exist";
        case SdoAbortCode::kNotMappable: return "object cannot be mapped to the PDO";
        case SdoAbortCode::kMappingTooLong: return "mapped objects exceed the PDO length";
        case SdoAbortCode::kParameterIncompatible: return "general parameter incompatibility";
        case SdoAbortCode::kDeviceIncompatible: return "general internal incompatibility in the device";
        case SdoAbortCode::kHardwareError: return "access failed due to hardware error";
        case SdoAbortCode::kLengthMismatch: return "data length does not match";
        case SdoAbortCode::kLengthTooHigh: return "data length too high";
        case SdoAbortCode::kLengthTooLow: return "data length too low";
        case SdoAbortCode::kNoSubIndex: return "sub-index does not exist";
        case SdoAbortCode::kValueInvalid: return "invalid value";
        case SdoAbortCode::kValueTooHigh: return "value too high";
        case SdoAbortCode::kValueTooLow: return "value too low";
        case SdoAbortCode::kGeneral: return "general error";
        case SdoAbortCode::kCannotStore: return "data cannot be transferred or stored";
        case SdoAbortCode::kLocalControl: return "data cannot be stored because of local control";
        case SdoAbortCode::kDeviceState: return "data cannot be stored in the present device state";
    }
    return "unknown abort code";
}

}  // namespace emask::protocol::canopen
