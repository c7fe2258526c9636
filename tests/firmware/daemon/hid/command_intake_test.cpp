// take_command(): what the service answers itself (docs/protocol.md §1.6, §1.8).
// Report bytes are written by hand from the docs.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <variant>
#include <vector>

#include "daemon/hid/command_intake.hpp"
#include "emask/protocol/hid/status.hpp"

namespace emask::firmware::daemon {
namespace {

namespace hid = protocol::hid;

std::vector<std::uint8_t> report64(std::initializer_list<std::uint8_t> head) {
    std::vector<std::uint8_t> r(64, 0);
    std::copy(head.begin(), head.end(), r.begin());
    return r;
}

TEST(HidCommandIntake, ValidStopIsACommand) {
    const auto r = report64({0x10, 0x07, 0x00, 0x06});  // stop, request 7
    const CommandIntake got = take_command(r);
    ASSERT_TRUE(std::holds_alternative<hid::Command>(got));
    EXPECT_EQ(std::get<hid::Command>(got).request_id, 7);
    EXPECT_TRUE(std::holds_alternative<hid::Stop>(std::get<hid::Command>(got).args));
}

TEST(HidCommandIntake, ArgumentOutOfRangeIsMalformedEchoingRawBytes) {
    // start-scan, request 0x1234, columns = 0 (must be >= 1)
    const auto r = report64({0x10, 0x34, 0x12, 0x03, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00});
    const CommandIntake got = take_command(r);
    ASSERT_TRUE(std::holds_alternative<RefusedCommand>(got));
    const hid::Reply& reply = std::get<RefusedCommand>(got).reply;
    EXPECT_EQ(reply.request_id, 0x1234);
    EXPECT_EQ(static_cast<std::uint8_t>(reply.opcode), 0x03);
    EXPECT_EQ(reply.result, hid::ResultCode::kMalformed);
    EXPECT_EQ(reply.payload_length, 0);
    EXPECT_EQ(std::get<RefusedCommand>(got).error.code, protocol::ErrorCode::kFieldOutOfRange);
}

TEST(HidCommandIntake, UnknownOpcodeEchoesTheByteAndEncodes) {
    const auto r = report64({0x10, 0x01, 0x80, 0x42});
    const CommandIntake got = take_command(r);
    ASSERT_TRUE(std::holds_alternative<RefusedCommand>(got));
    const hid::Reply& reply = std::get<RefusedCommand>(got).reply;
    EXPECT_EQ(reply.result, hid::ResultCode::kUnknownOpcode);
    std::array<std::uint8_t, 64> out{};
    ASSERT_TRUE(hid::encode(reply, out).ok());
    const std::array<std::uint8_t, 9> expected{0x03, 0x01, 0x80, 0x42, 0x03, 0x00, 0x01, 0x00, 0x00};
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), out.begin()));
}

TEST(HidCommandIntake, ZeroOpcodeIsUnknownOpcode) {
    const CommandIntake got = take_command(report64({0x10, 0x02, 0x00, 0x00}));
    ASSERT_TRUE(std::holds_alternative<RefusedCommand>(got));
    EXPECT_EQ(std::get<RefusedCommand>(got).reply.result, hid::ResultCode::kUnknownOpcode);
}

TEST(HidCommandIntake, WrongReportIdIsMalformed) {
    const CommandIntake got = take_command(report64({0x11, 0x05, 0x00, 0x01}));
    ASSERT_TRUE(std::holds_alternative<RefusedCommand>(got));
    const hid::Reply& reply = std::get<RefusedCommand>(got).reply;
    EXPECT_EQ(reply.result, hid::ResultCode::kMalformed);
    EXPECT_EQ(reply.request_id, 5);
    EXPECT_EQ(static_cast<std::uint8_t>(reply.opcode), 0x01);
}

TEST(HidCommandIntake, ShortReportIsMalformedWithZeroEchoPastItsEnd) {
    const std::vector<std::uint8_t> r{0x10, 0x09};
    const CommandIntake got = take_command(r);
    ASSERT_TRUE(std::holds_alternative<RefusedCommand>(got));
    const hid::Reply& reply = std::get<RefusedCommand>(got).reply;
    EXPECT_EQ(reply.result, hid::ResultCode::kMalformed);
    EXPECT_EQ(reply.request_id, 9);
    EXPECT_EQ(static_cast<std::uint8_t>(reply.opcode), 0x00);
    EXPECT_EQ(std::get<RefusedCommand>(got).error.code, protocol::ErrorCode::kWrongLength);
}

TEST(HidCommandIntake, BusyReplyEchoesTheDecodedCommand) {
    hid::Command command{0xBEEF, hid::ClearFault{hid::fault::kEstop}};
    const hid::Reply reply = make_busy_reply(command);
    EXPECT_EQ(reply.request_id, 0xBEEF);
    EXPECT_EQ(reply.opcode, hid::Opcode::kClearFault);
    EXPECT_EQ(reply.result, hid::ResultCode::kBusy);
    EXPECT_EQ(reply.part_count, 1);
}

}  // namespace
}  // namespace emask::firmware::daemon
