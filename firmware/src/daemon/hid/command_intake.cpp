#include "daemon/hid/command_intake.hpp"

#include <cstddef>

namespace emask::firmware::daemon {

namespace hid = protocol::hid;

namespace {

std::uint8_t byte_at(protocol::ByteSpan report, std::size_t index) noexcept {
    return index < report.size() ? report[index] : std::uint8_t{0};
}

}  // namespace

hid::Reply make_service_reply(std::uint16_t request_id, std::uint8_t opcode_byte,
                              hid::ResultCode result) noexcept {
    hid::Reply reply;
    reply.request_id = request_id;
    // The Reply encoder accepts any opcode byte with kUnknownOpcode/kMalformed,
    // which is exactly when the byte may be outside the enum.
    reply.opcode = static_cast<hid::Opcode>(opcode_byte);
    reply.result = result;
    reply.part_index = 0;
    reply.part_count = 1;
    reply.payload_length = 0;
    return reply;
}

hid::Reply make_busy_reply(const hid::Command& command) noexcept {
    return make_service_reply(command.request_id, static_cast<std::uint8_t>(hid::opcode_of(command.args)),
                              hid::ResultCode::kBusy);
}

CommandIntake take_command(protocol::ByteSpan report) noexcept {
    protocol::Result<hid::Command> decoded = hid::decode_command(report);
    if (decoded) return std::move(*decoded);

    const auto request_id =
        static_cast<std::uint16_t>(byte_at(report, 1) | (static_cast<unsigned>(byte_at(report, 2)) << 8));
    const std::uint8_t opcode_byte = byte_at(report, 3);
    const protocol::DecodeError error = decoded.error();
    const hid::ResultCode result = error.code == protocol::ErrorCode::kUnknownOpcode
                                       ? hid::ResultCode::kUnknownOpcode
                                       : hid::ResultCode::kMalformed;
    return RefusedCommand{make_service_reply(request_id, opcode_byte, result), error};
}

}  // namespace emask::firmware::daemon
