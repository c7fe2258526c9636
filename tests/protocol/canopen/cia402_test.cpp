// CiA 402: statusword decode with distractor bits, controlword commands, the
// walk toward operation enabled against a small reference drive, the fault
// reset edge, modes, homing status, the PP handshake and angle units.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "emask/protocol/canopen/cia402.hpp"
#include "emask/protocol/canopen/objects.hpp"
#include "emask/protocol/canopen/units.hpp"
#include "test_util.hpp"

namespace emask::protocol::canopen::cia402 {
namespace {

using test::fails_with;

constexpr PowerState kAllStates[kPowerStateCount] = {
    PowerState::kNotReadyToSwitchOn,  PowerState::kSwitchOnDisabled,
    PowerState::kReadyToSwitchOn,     PowerState::kSwitchedOn,
    PowerState::kOperationEnabled,    PowerState::kQuickStopActive,
    PowerState::kFaultReactionActive, PowerState::kFault,
};

// The table of docs/protocol-canopen.md, written out again here.
struct TableRow {
    PowerState state;
    std::uint16_t mask;
    std::uint16_t value;
};
constexpr TableRow kTable[] = {
    {PowerState::kNotReadyToSwitchOn, 0x4F, 0x00},  {PowerState::kSwitchOnDisabled, 0x4F, 0x40},
    {PowerState::kReadyToSwitchOn, 0x6F, 0x21},     {PowerState::kSwitchedOn, 0x6F, 0x23},
    {PowerState::kOperationEnabled, 0x6F, 0x27},    {PowerState::kQuickStopActive, 0x6F, 0x07},
    {PowerState::kFaultReactionActive, 0x4F, 0x0F}, {PowerState::kFault, 0x4F, 0x08},
};

TEST(canopen_Cia402, StatuswordLiteralGoldens) {
    EXPECT_EQ(*decode_power_state(0x0000), PowerState::kNotReadyToSwitchOn);
    EXPECT_EQ(*decode_power_state(0x0250), PowerState::kSwitchOnDisabled);  // remote + voltage
    EXPECT_EQ(*decode_power_state(0x0231), PowerState::kReadyToSwitchOn);
    EXPECT_EQ(*decode_power_state(0x0233), PowerState::kSwitchedOn);
    EXPECT_EQ(*decode_power_state(0x0237), PowerState::kOperationEnabled);
    EXPECT_EQ(*decode_power_state(0x1637), PowerState::kOperationEnabled);  // target reached + bit 12
    EXPECT_EQ(*decode_power_state(0x0217), PowerState::kQuickStopActive);
    EXPECT_EQ(*decode_power_state(0x021F), PowerState::kFaultReactionActive);
    EXPECT_EQ(*decode_power_state(0x0218), PowerState::kFault);
    EXPECT_EQ(*decode_power_state(0x0238), PowerState::kFault);
}

TEST(canopen_Cia402, EveryStateDecodesWithDistractorBits) {
    std::mt19937 rng(0x402);
    for (const TableRow& row : kTable) {
        const StateMask m = state_mask(row.state);
        EXPECT_EQ(m.mask, row.mask) << to_string(row.state);
        EXPECT_EQ(m.value, row.value) << to_string(row.state);
        EXPECT_EQ(*decode_power_state(row.value), row.state);
        const auto all_distractors = static_cast<std::uint16_t>(row.value | (0xFFFF & ~row.mask));
        EXPECT_EQ(*decode_power_state(all_distractors), row.state) << std::hex << all_distractors;
        for (int i = 0; i < 500; ++i) {
            const auto sw = static_cast<std::uint16_t>(row.value | (rng() & ~row.mask & 0xFFFF));
            auto r = decode_power_state(sw);
            ASSERT_TRUE(r.ok()) << std::hex << sw;
            EXPECT_EQ(*r, row.state) << std::hex << sw;
        }
    }
}

TEST(canopen_Cia402, StatePatternsAreDisjointAndTheRestIsRefused) {
    // Bits 0..3, 5, 6 decide; walk all 64 patterns.
    int decoded = 0;
    for (unsigned bits = 0; bits < 64; ++bits) {
        const auto sw = static_cast<std::uint16_t>((bits & 0x0F) | ((bits & 0x30) << 1));
        int matches = 0;
        for (const TableRow& row : kTable) matches += (sw & row.mask) == row.value;
        ASSERT_LE(matches, 1) << std::hex << sw;
        auto r = decode_power_state(sw);
        EXPECT_EQ(r.ok(), matches == 1) << std::hex << sw;
        if (matches == 0) {
            EXPECT_TRUE(fails_with(r, ErrorCode::kFieldOutOfRange, "Statusword.state"));
        }
        decoded += r.ok();
    }
    EXPECT_GT(decoded, 8);
    EXPECT_LT(decoded, 64);
    EXPECT_TRUE(fails_with(decode_power_state(0x0001), ErrorCode::kFieldOutOfRange, "Statusword.state"));
    EXPECT_TRUE(fails_with(decode_power_state(0x0041), ErrorCode::kFieldOutOfRange, "Statusword.state"));
}

TEST(canopen_Cia402, BitConstantsMatchTheProfile) {
    EXPECT_EQ(cw::kFaultReset, 0x0080);
    EXPECT_EQ(cw::kHalt, 0x0100);
    EXPECT_EQ(cw::kNewSetPoint, 0x0010);
    EXPECT_EQ(cw::kChangeSetImmediately, 0x0020);
    EXPECT_EQ(cw::kRelative, 0x0040);
    EXPECT_EQ(sw::kTargetReached, 0x0400);
    EXPECT_EQ(sw::kSetPointAcknowledge, 0x1000);
    EXPECT_EQ(sw::kSpeedZero, 0x1000);
    EXPECT_EQ(sw::kHomingError, 0x2000);
    EXPECT_EQ(sw::kVoltageEnabled, 0x0010);
    EXPECT_EQ(od::kControlword, 0x6040);
    EXPECT_EQ(od::kStatusword, 0x6041);
    EXPECT_EQ(od::kModesOfOperation, 0x6060);
    EXPECT_EQ(od::kModesOfOperationDisplay, 0x6061);
    EXPECT_EQ(od::kPositionActualValue, 0x6064);
    EXPECT_EQ(od::kVelocityActualValue, 0x606C);
    EXPECT_EQ(od::kTargetPosition, 0x607A);
    EXPECT_EQ(od::kTargetVelocity, 0x60FF);
    EXPECT_EQ(od::kSupportedDriveModes, 0x6502);
}

TEST(canopen_Cia402, CommandWords) {
    EXPECT_EQ(command_bits(DriveCommand::kShutdown), 0x06);
    EXPECT_EQ(command_bits(DriveCommand::kSwitchOn), 0x07);
    EXPECT_EQ(command_bits(DriveCommand::kEnableOperation), 0x0F);
    EXPECT_EQ(command_bits(DriveCommand::kDisableVoltage), 0x00);
    EXPECT_EQ(command_bits(DriveCommand::kQuickStop), 0x02);
    EXPECT_EQ(command_bits(DriveCommand::kDisableOperation), 0x07);
    EXPECT_EQ(command_bits(DriveCommand::kFaultReset), 0x80);
    EXPECT_EQ(make_controlword(DriveCommand::kEnableOperation, 0x8170), 0x017F) << "bit 15 is not a mode bit";
    EXPECT_EQ(make_controlword(DriveCommand::kShutdown, 0x0080), 0x0006) << "bit 7 is not a mode bit";
    EXPECT_EQ(make_controlword(DriveCommand::kEnableOperation, cw::kNewSetPoint), 0x001F);
}

TEST(canopen_Cia402, DecodeCommandTable) {
    EXPECT_EQ(decode_command(0x0006), DriveCommand::kShutdown);
    EXPECT_EQ(decode_command(0x000E), DriveCommand::kShutdown);
    EXPECT_EQ(decode_command(0x0007), DriveCommand::kSwitchOn);
    EXPECT_EQ(decode_command(0x000F), DriveCommand::kEnableOperation);
    EXPECT_EQ(decode_command(0x017F), DriveCommand::kEnableOperation);
    EXPECT_EQ(decode_command(0x0000), DriveCommand::kDisableVoltage);
    EXPECT_EQ(decode_command(0x000D), DriveCommand::kDisableVoltage);
    EXPECT_EQ(decode_command(0x0002), DriveCommand::kQuickStop);
    EXPECT_EQ(decode_command(0x000B), DriveCommand::kQuickStop);
    EXPECT_TRUE(is_fault_reset_edge(0x0000, 0x0080));
    EXPECT_TRUE(is_fault_reset_edge(0x000F, 0x0086));
    EXPECT_FALSE(is_fault_reset_edge(0x0080, 0x0080));
    EXPECT_FALSE(is_fault_reset_edge(0x0080, 0x0000));
    EXPECT_FALSE(is_fault_reset_edge(0x0000, 0x0000));
}

// A reference drive written from the CiA 402 state diagram, with its own
// decoding of the command masks (bit 7 must be 0 for every command but fault
// reset, which acts on the 0 -> 1 edge only).
class ReferenceDrive {
public:
    explicit ReferenceDrive(PowerState start, bool fault_persists = false)
        : state_(start), fault_persists_(fault_persists) {}

    PowerState state() const { return state_; }
    int resets() const { return resets_; }

    // A statusword for the state with bits that are not state set around it.
    std::uint16_t statusword() const {
        std::uint16_t base = 0;
        for (const TableRow& row : kTable) {
            if (row.state == state_) base = row.value;
        }
        return static_cast<std::uint16_t>(base | 0x0200 | 0x0010 |
                                          (state_ == PowerState::kFault ? 0x0080 : 0));
    }

    void cycle(std::uint16_t cw_word) {
        const bool edge = (previous_ & 0x80) == 0 && (cw_word & 0x80) != 0;
        previous_ = cw_word;
        const bool shutdown = (cw_word & 0x87) == 0x06;
        const bool switch_on = (cw_word & 0x8F) == 0x07;
        const bool enable = (cw_word & 0x8F) == 0x0F;
        const bool disable_voltage = (cw_word & 0x82) == 0x00;
        const bool quick_stop = (cw_word & 0x86) == 0x02;
        switch (state_) {
            case PowerState::kNotReadyToSwitchOn: state_ = PowerState::kSwitchOnDisabled; break;
            case PowerState::kSwitchOnDisabled:
                if (shutdown) state_ = PowerState::kReadyToSwitchOn;
                break;
            case PowerState::kReadyToSwitchOn:
                if (switch_on) state_ = PowerState::kSwitchedOn;
                if (disable_voltage || quick_stop) state_ = PowerState::kSwitchOnDisabled;
                break;
            case PowerState::kSwitchedOn:
                if (enable) state_ = PowerState::kOperationEnabled;
                if (shutdown) state_ = PowerState::kReadyToSwitchOn;
                if (disable_voltage || quick_stop) state_ = PowerState::kSwitchOnDisabled;
                break;
            case PowerState::kOperationEnabled:
                if (switch_on) state_ = PowerState::kSwitchedOn;
                if (shutdown) state_ = PowerState::kReadyToSwitchOn;
                if (disable_voltage) state_ = PowerState::kSwitchOnDisabled;
                if (quick_stop) state_ = PowerState::kQuickStopActive;
                break;
            case PowerState::kQuickStopActive:  // 0x605A = 6: stays until told
                if (disable_voltage) state_ = PowerState::kSwitchOnDisabled;
                break;
            case PowerState::kFaultReactionActive: state_ = PowerState::kFault; break;
            case PowerState::kFault:
                if (edge) {
                    ++resets_;
                    state_ =
                        fault_persists_ ? PowerState::kFaultReactionActive : PowerState::kSwitchOnDisabled;
                }
                break;
        }
    }

private:
    PowerState state_;
    bool fault_persists_;
    std::uint16_t previous_ = 0x0080;  // worst case: bit 7 left high by an earlier master
    int resets_ = 0;
};

TEST(canopen_Cia402, WalkFromEveryStateReachesOperationEnabled) {
    for (PowerState start : kAllStates) {
        ReferenceDrive drive(start);
        std::uint16_t previous = 0x0080;
        int cycles = 0;
        while ((drive.statusword() & 0x6F) != 0x27 && cycles < 20) {
            auto state = decode_power_state(drive.statusword());
            ASSERT_TRUE(state.ok());
            ASSERT_EQ(*state, drive.state());
            const std::uint16_t next = next_controlword_toward_enabled(*state, previous);
            EXPECT_EQ(next & ~cw::kStateMachineBits, 0) << "only state-machine bits";
            drive.cycle(next);
            previous = next;
            ++cycles;
        }
        EXPECT_EQ(drive.statusword() & 0x6F, 0x27) << "from " << to_string(start);
        EXPECT_LE(cycles, 7) << "from " << to_string(start);
        // Once enabled it stays enabled.
        for (int i = 0; i < 5; ++i) {
            previous = next_controlword_toward_enabled(*decode_power_state(drive.statusword()), previous);
            drive.cycle(previous);
        }
        EXPECT_EQ(drive.state(), PowerState::kOperationEnabled);
    }
}

TEST(canopen_Cia402, FaultResetNeedsARisingEdge) {
    // Bit 7 left high from last cycle: first drop it, then raise it.
    EXPECT_EQ(next_controlword_toward_enabled(PowerState::kFault, 0x0080), 0x0000);
    EXPECT_EQ(next_controlword_toward_enabled(PowerState::kFault, 0x0000), 0x0080);
    EXPECT_EQ(next_controlword_toward_enabled(PowerState::kFault, 0x000F), 0x0080);
    EXPECT_EQ(next_controlword_toward_enabled(PowerState::kFaultReactionActive, 0x0080), 0x0000);

    // Holding bit 7 high resets once, not every cycle.
    ReferenceDrive held(PowerState::kFault, /*fault_persists=*/true);
    held.cycle(0x0000);
    for (int i = 0; i < 10; ++i) held.cycle(0x0080);
    EXPECT_EQ(held.resets(), 1);
    EXPECT_EQ(held.state(), PowerState::kFault);

    // The walk produces a fresh edge every other cycle while the fault persists.
    ReferenceDrive stuck(PowerState::kFault, true);
    std::uint16_t previous = 0x0080;
    for (int i = 0; i < 12; ++i) {
        previous = next_controlword_toward_enabled(*decode_power_state(stuck.statusword()), previous);
        stuck.cycle(previous);
    }
    EXPECT_GE(stuck.resets(), 3);
    EXPECT_LE(stuck.resets(), 6);
}

TEST(canopen_Cia402, OperationModes) {
    EXPECT_EQ(*decode_operation_mode(1), OperationMode::kProfilePosition);
    EXPECT_EQ(*decode_operation_mode(3), OperationMode::kProfileVelocity);
    EXPECT_EQ(*decode_operation_mode(6), OperationMode::kHoming);
    for (int v : {0, 2, 4, 5, 7, 8, 9, 10, -1, 127, -128}) {
        EXPECT_TRUE(fails_with(decode_operation_mode(static_cast<std::int8_t>(v)),
                               ErrorCode::kFieldOutOfRange, "ModesOfOperation"))
            << v;
    }
    EXPECT_EQ(supported_mode_bit(OperationMode::kProfilePosition), 0x01U);
    EXPECT_EQ(supported_mode_bit(OperationMode::kProfileVelocity), 0x04U);
    EXPECT_EQ(supported_mode_bit(OperationMode::kHoming), 0x20U);
    EXPECT_TRUE(supports_mode(0x25, OperationMode::kHoming));
    EXPECT_FALSE(supports_mode(0x05, OperationMode::kHoming));
    EXPECT_FALSE(supports_mode(0x01, OperationMode::kProfileVelocity));
}

TEST(canopen_Cia402, HomingStatusUnderMask0x3400) {
    EXPECT_EQ(*decode_homing_status(0x0237), HomingStatus::kInProgress);
    EXPECT_EQ(*decode_homing_status(0x0637), HomingStatus::kInterrupted);
    EXPECT_EQ(*decode_homing_status(0x1237), HomingStatus::kAttained);
    EXPECT_EQ(*decode_homing_status(0x1637), HomingStatus::kCompleted);
    EXPECT_EQ(*decode_homing_status(0x2237), HomingStatus::kErrorMoving);
    EXPECT_EQ(*decode_homing_status(0x2637), HomingStatus::kErrorStopped);
    EXPECT_EQ(*decode_homing_status(0xDFFF), HomingStatus::kCompleted) << "all other bits set, bit 13 clear";
    EXPECT_TRUE(fails_with(decode_homing_status(0x3237), ErrorCode::kFieldOutOfRange, "Statusword.homing"));
    EXPECT_TRUE(fails_with(decode_homing_status(0x3637), ErrorCode::kFieldOutOfRange, "Statusword.homing"));
}

TEST(canopen_Cia402, ProfilePositionHandshake) {
    // Idle, ack low: a start raises bit 4 (and 5 / 6 as asked).
    auto s = pp_set_point_step(PpPhase::kIdle, 0x0237, true, true, false);
    EXPECT_EQ(s.phase, PpPhase::kAwaitAck);
    EXPECT_EQ(s.mode_bits, 0x0030);
    EXPECT_EQ(pp_set_point_step(PpPhase::kIdle, 0x0237, true, false, true).mode_bits, 0x0050);
    EXPECT_EQ(pp_set_point_step(PpPhase::kIdle, 0x0237, false, false, false).phase, PpPhase::kIdle);
    // Bit 12 already high after enable: wait, do not start.
    s = pp_set_point_step(PpPhase::kIdle, 0x1237, true, false, false);
    EXPECT_EQ(s.phase, PpPhase::kIdle);
    EXPECT_EQ(s.mode_bits, 0);
    EXPECT_FALSE(pp_ready_for_set_point(0x1237));
    EXPECT_TRUE(pp_ready_for_set_point(0x0237));
    // Bit 4 stays high until the ack.
    s = pp_set_point_step(PpPhase::kAwaitAck, 0x0237, false, false, false);
    EXPECT_EQ(s.phase, PpPhase::kAwaitAck);
    EXPECT_EQ(s.mode_bits, 0x0010);
    s = pp_set_point_step(PpPhase::kAwaitAck, 0x1237, false, false, false);
    EXPECT_EQ(s.phase, PpPhase::kAwaitAckClear);
    EXPECT_EQ(s.mode_bits, 0);
    EXPECT_EQ(pp_set_point_step(PpPhase::kAwaitAckClear, 0x1237, true, false, false).phase,
              PpPhase::kAwaitAckClear);
    EXPECT_EQ(pp_set_point_step(PpPhase::kAwaitAckClear, 0x0637, true, false, false).phase, PpPhase::kIdle);
    EXPECT_EQ(make_controlword(DriveCommand::kEnableOperation, 0x0030), 0x003F);
}

// ------------------------------------------------------------------- units ---

TEST(canopen_Units, CountsAndDegrees) {
    EXPECT_DOUBLE_EQ(*counts_to_deg(1 << 20, kDefaultCountsPerTurn), 360.0);
    EXPECT_DOUBLE_EQ(*counts_to_deg(1 << 18, kDefaultCountsPerTurn), 90.0);
    EXPECT_DOUBLE_EQ(*counts_to_deg(-(1 << 19), kDefaultCountsPerTurn), -180.0);
    EXPECT_DOUBLE_EQ(*counts_to_deg(1, 360), 1.0);
    EXPECT_EQ(*deg_to_counts(90.0, kDefaultCountsPerTurn), 262144);
    EXPECT_EQ(*deg_to_counts(-90.0, kDefaultCountsPerTurn), -262144);
    EXPECT_EQ(*deg_to_counts(0.4, 360), 0);
    EXPECT_EQ(*deg_to_counts(0.5, 360), 1);
    EXPECT_EQ(*deg_to_counts(-0.5, 360), -1);
    EXPECT_EQ(*deg_per_s_to_counts_per_s(36.0, 3600), 360);
    EXPECT_DOUBLE_EQ(*counts_per_s_to_deg_per_s(360, 3600), 36.0);
}

TEST(canopen_Units, Bounds) {
    EXPECT_TRUE(fails_with(counts_to_deg(1, 0), ErrorCode::kFieldOutOfRange, "counts_per_turn"));
    EXPECT_TRUE(fails_with(deg_to_counts(1.0, 0), ErrorCode::kFieldOutOfRange, "counts_per_turn"));
    EXPECT_TRUE(fails_with(deg_to_counts(std::nan(""), 360), ErrorCode::kFieldOutOfRange, "deg"));
    EXPECT_TRUE(fails_with(deg_to_counts(std::numeric_limits<double>::infinity(), 360),
                           ErrorCode::kFieldOutOfRange, "deg"));
    // counts_per_turn 360: one count per degree, so the i32 limits are degrees.
    EXPECT_EQ(*deg_to_counts(2147483647.0, 360), std::numeric_limits<std::int32_t>::max());
    EXPECT_TRUE(fails_with(deg_to_counts(2147483648.0, 360), ErrorCode::kFieldOutOfRange, "deg"));
    EXPECT_EQ(*deg_to_counts(-2147483648.0, 360), std::numeric_limits<std::int32_t>::min());
    EXPECT_TRUE(fails_with(deg_to_counts(-2147483649.0, 360), ErrorCode::kFieldOutOfRange, "deg"));
    // At 2^20 counts per turn i32 covers +-2047 turns.
    EXPECT_TRUE(deg_to_counts(2047.0 * 360.0, kDefaultCountsPerTurn).ok());
    EXPECT_FALSE(deg_to_counts(2048.0 * 360.0, kDefaultCountsPerTurn).ok());
}

TEST(canopen_Units, RandomRoundTrip) {
    std::mt19937 rng(360);
    std::uniform_int_distribution<std::int32_t> counts(-(1 << 30), 1 << 30);
    for (int i = 0; i < 10000; ++i) {
        const std::int32_t c = counts(rng);
        const std::uint32_t cpt = (rng() % 2) ? kDefaultCountsPerTurn : 1 + rng() % 100000;
        auto deg = counts_to_deg(c, cpt);
        ASSERT_TRUE(deg.ok());
        auto back = deg_to_counts(*deg, cpt);
        ASSERT_TRUE(back.ok());
        EXPECT_EQ(*back, c);
    }
}

}  // namespace
}  // namespace emask::protocol::canopen::cia402
