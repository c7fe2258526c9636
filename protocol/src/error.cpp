#include "emask/protocol/error.hpp"

#include <string>

namespace emask::protocol {

const char* to_string(ErrorCode code) noexcept {
    switch (code) {
        case ErrorCode::kWrongLength: return "wrong-length";
        case ErrorCode::kUnknownReport: return "unknown-report";
        case ErrorCode::kUnknownOpcode: return "unknown-opcode";
        case ErrorCode::kBadCrc: return "bad-crc";
        case ErrorCode::kFieldOutOfRange: return "field-out-of-range";
        case ErrorCode::kBadMagic: return "bad-magic";
        case ErrorCode::kInconsistent: return "inconsistent";
    }
    return "unknown-error";
}

std::string DecodeError::message() const {
    std::string out = field ? field : "?";
    out += " at byte ";
    out += std::to_string(offset);
    out += ": ";
    out += to_string(code);
    return out;
}

}  // namespace emask::protocol
