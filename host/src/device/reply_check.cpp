#include "device/reply_check.hpp"

#include <sstream>

#include "device/device_client.hpp"

namespace emask::host::device {

namespace ph = protocol::hid;

std::string opcode_text(ph::Opcode opcode) {
    const char* name = ph::to_string(opcode);
    std::ostringstream os;
    os << name;
    if (std::string_view(name) == "unknown") os << " (0x" << std::hex << static_cast<int>(opcode) << ")";
    return os.str();
}

std::string fault_names(std::uint32_t fault_bits) {
    if (fault_bits == 0) return "none";
    std::string out;
    for (unsigned bit = 0; bit < 32; ++bit) {
        if ((fault_bits & (1U << bit)) == 0) continue;
        const char* name = ph::fault_bit_name(bit);
        if (!out.empty()) out += '|';
        out += name ? std::string(name) : "bit" + std::to_string(bit);
    }
    return out;
}

Status check_reply(const ph::Reply& reply, const std::optional<ph::Status>& last_status) {
    const std::string op = opcode_text(reply.opcode);
    const std::string result = ph::to_string(reply.result);
    const std::string refused = op + " refused (" + result + "): ";
    switch (reply.result) {
        case ph::ResultCode::kOk:
        case ph::ResultCode::kLimited: return Status::ok();
        case ph::ResultCode::kBadState: {
            const std::string state = last_status ? std::string(" ") + ph::to_string(last_status->state)
                                                  : std::string(" (state unknown)");
            return Status(StatusCode::kUnsupported, refused + "not allowed in state" + state);
        }
        case ph::ResultCode::kBadArgument:
            return Status(StatusCode::kInvalidArgument,
                          refused + "an argument is outside what this appliance accepts");
        case ph::ResultCode::kUnknownOpcode:
            return Status(
                StatusCode::kUnsupported,
                op + " failed (" + result + "): the firmware does not know " + op + " (older firmware?)");
        case ph::ResultCode::kMalformed:
            return Status(StatusCode::kProtocol,
                          op + " failed (" + result + "): the firmware could not decode the command report");
        case ph::ResultCode::kBusy:
            return Status(StatusCode::kBusy, refused + "the appliance is busy; try again");
        case ph::ResultCode::kNotFound:
            return Status(StatusCode::kNotFound, op + " failed (" + result + "): no such session or file");
        case ph::ResultCode::kStorageError:
            return Status(StatusCode::kIo,
                          op + " failed (" + result + "): the appliance's session storage failed");
        case ph::ResultCode::kFaultActive: {
            const std::string faults =
                last_status ? fault_names(last_status->fault_bits) : std::string("unknown");
            return Status(StatusCode::kUnsupported,
                          refused + "faults latched: " + faults + " (clear them with clear-fault)");
        }
        case ph::ResultCode::kInternalError:
            return Status(StatusCode::kProtocol,
                          op + " failed (" + result + "): the firmware failed (see its log)");
    }
    std::ostringstream os;
    os << op << " failed: result code " << static_cast<int>(reply.result) << " is not one this host knows";
    return Status(StatusCode::kProtocol, os.str());
}

}  // namespace emask::host::device
