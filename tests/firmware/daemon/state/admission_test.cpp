// Every cell of the admission table in docs/firmware-state.md, written out by
// hand (not derived from the implementation).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "daemon/state/daemon_state.hpp"

namespace emask::firmware::daemon {
namespace {

using protocol::hid::DaemonState;
using protocol::hid::Opcode;
using protocol::hid::ResultCode;

constexpr ResultCode ok = ResultCode::kOk;
constexpr ResultCode busy = ResultCode::kBusy;
constexpr ResultCode bad = ResultCode::kBadState;
constexpr ResultCode flt = ResultCode::kFaultActive;

// Column order of every row below.
constexpr std::array<Opcode, 11> kOpcodes{Opcode::kGetInfo,       Opcode::kGetStatus,    Opcode::kStartScan,
                                          Opcode::kStartTracking, Opcode::kSetSpots,     Opcode::kStop,
                                          Opcode::kSetLight,      Opcode::kListSessions, Opcode::kFetchBlob,
                                          Opcode::kDeleteSession, Opcode::kClearFault};
using Row = std::array<ResultCode, 11>;

void expect_row(DaemonState state, const Row& expected) {
    for (std::size_t i = 0; i < kOpcodes.size(); ++i) {
        EXPECT_EQ(admit_command(state, kOpcodes[i]), expected[i])
            << protocol::hid::to_string(state) << " / " << protocol::hid::to_string(kOpcodes[i]);
    }
}

// The table of docs/firmware-state.md, one row per state (DaemonState order).
// clang-format off
constexpr std::array<Row, 7> kExpected{{
    //  info status scan  track spots stop  light list  fetch delete clear
    {ok,  ok,    busy, busy, busy, busy, busy, busy, busy, busy,  busy},  // boot
    {ok,  ok,    ok,   ok,   ok,   ok,   ok,   ok,   ok,   ok,    ok},    // idle
    {ok,  ok,    bad,  bad,  bad,  ok,   bad,  ok,   ok,   bad,   ok},    // homing
    {ok,  ok,    bad,  bad,  bad,  ok,   bad,  ok,   ok,   bad,   ok},    // scanning
    {ok,  ok,    bad,  bad,  ok,   ok,   ok,   ok,   ok,   bad,   ok},    // tracking
    {ok,  ok,    flt,  flt,  flt,  ok,   flt,  ok,   ok,   ok,    ok},    // fault
    {ok,  ok,    flt,  flt,  flt,  ok,   flt,  ok,   ok,   ok,    ok},    // estop
}};
// clang-format on

void expect_state_row(DaemonState state) { expect_row(state, kExpected[static_cast<std::size_t>(state)]); }

TEST(StateAdmission, Boot) { expect_state_row(DaemonState::kBoot); }
TEST(StateAdmission, Idle) { expect_state_row(DaemonState::kIdle); }
TEST(StateAdmission, Homing) { expect_state_row(DaemonState::kHoming); }
TEST(StateAdmission, Scanning) { expect_state_row(DaemonState::kScanning); }
TEST(StateAdmission, Tracking) { expect_state_row(DaemonState::kTracking); }
TEST(StateAdmission, Fault) { expect_state_row(DaemonState::kFault); }
TEST(StateAdmission, Estop) { expect_state_row(DaemonState::kEstop); }

TEST(StateAdmission, UnknownOpcodeAndStateAreRefused) {
    EXPECT_EQ(admit_command(DaemonState::kIdle, static_cast<Opcode>(0x00)), ResultCode::kUnknownOpcode);
    EXPECT_EQ(admit_command(DaemonState::kIdle, static_cast<Opcode>(0x0C)), ResultCode::kUnknownOpcode);
    EXPECT_EQ(admit_command(static_cast<DaemonState>(7), Opcode::kStartScan), ResultCode::kUnknownOpcode);
}

TEST(StateAdmission, MachineAdmitsByItsCurrentState) {
    DaemonStateMachine machine;
    EXPECT_EQ(machine.admit(Opcode::kStartScan), busy);
    ASSERT_TRUE(machine.finish_boot(1));
    EXPECT_EQ(machine.admit(Opcode::kStartScan), ok);
    ASSERT_TRUE(machine.begin(DaemonState::kTracking, "start-tracking", 2));
    EXPECT_EQ(machine.admit(Opcode::kSetLight), ok);
    EXPECT_EQ(machine.admit(Opcode::kStartScan), bad);
    machine.raise(protocol::hid::fault::kCameraStall, "no frame for 500 ms", 3);
    EXPECT_EQ(machine.admit(Opcode::kSetLight), flt);
    EXPECT_EQ(machine.admit(Opcode::kDeleteSession), ok);
}

}  // namespace
}  // namespace emask::firmware::daemon
