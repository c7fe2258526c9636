// What the turntable master reports: phase, activity, drive state, position,
// faults. Plain values, copyable, no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "emask/drivers/clock.hpp"
#include "emask/protocol/canopen/cia402.hpp"
#include "emask/protocol/canopen/nmt.hpp"

namespace emask::drivers {

// Communication with the drive (CiA 301 side).
enum class TurntablePhase : std::uint8_t {
    kIdle,         // not started
    kResetting,    // NMT reset communication sent, waiting for the boot-up
    kProbing,      // NMT pre-operational sent, reading 0x1000 until the drive answers
    kConfiguring,  // SDO writes: PDO mapping, heartbeat, profile parameters
    kStarting,     // NMT start sent, SYNC running, waiting for the first TPDO
    kRunning,      // PDOs flowing every SYNC
    kFailed,       // communication lost or refused; enable() / fault_reset() restart it
};

// What the master is doing with the drive (CiA 402 side).
enum class TurntableActivity : std::uint8_t {
    kIdle,            // nothing in progress (the last command completed)
    kEnabling,        // walking the power state machine to operation enabled
    kDisabling,       // shutdown to ready to switch on
    kFaultResetting,  // bit-7 edge, waiting to leave fault
    kChangingMode,    // writing 0x6060 (and mode parameters), waiting for 0x6061
    kSpinning,        // profile velocity at the commanded speed
    kMoving,          // profile position toward the commanded target
    kHoming,          // homing running
    kStopping,        // ramping to standstill (halt / zero velocity)
    kQuickStopping,   // quick stop commanded
};

enum class TurntableFault : std::uint8_t {
    kNone,
    kNoResponse,       // the drive did not answer (SDO probe, first TPDO)
    kNotADrive,        // 0x1000 says it is not a CiA 402 device
    kSdoAbort,         // the drive refused a write (sdo_index/sub/abort_code)
    kSdoTimeout,       // an SDO request went unanswered
    kNodeReset,        // boot-up while running: the drive rebooted
    kNmtState,         // the drive left NMT operational
    kHeartbeatLost,    // no heartbeat within heartbeat_timeout_ms
    kPdoTimeout,       // no TPDO within pdo_timeout_us while running
    kEmergency,        // EMCY received (emcy_code)
    kDriveFault,       // the statusword shows fault
    kFaultPersists,    // fault reset edges did not clear it
    kStateTimeout,     // a power state walk did not finish
    kModeTimeout,      // 0x6061 did not confirm the mode
    kSetPointTimeout,  // no set-point acknowledge (statusword bit 12)
    kMoveTimeout,      // goto() did not arrive
    kHomingError,      // homing status error (0x2000 / 0x2400) or interrupted
    kHomingTimeout,    // homing did not complete
    kBusOff,           // our CAN controller went bus-off
    kPdoError,         // a TPDO had the wrong length (another mapping?)
};

const char* to_string(TurntablePhase phase) noexcept;
const char* to_string(TurntableActivity activity) noexcept;
const char* to_string(TurntableFault fault) noexcept;

// One EMCY as received.
struct EmcyRecord {
    MonotonicUs timestamp_us = 0;
    std::uint16_t code = 0;           // CiA 301 error code (0 = error reset)
    std::uint8_t error_register = 0;  // 0x1001
    std::array<std::uint8_t, 5> manufacturer{};
};

struct TurntableStatus {
    TurntablePhase phase = TurntablePhase::kIdle;
    TurntableActivity activity = TurntableActivity::kIdle;

    std::optional<protocol::canopen::NmtState> nmt_state;              // from the last heartbeat
    std::optional<protocol::canopen::cia402::PowerState> power_state;  // from the last statusword
    std::uint16_t statusword = 0;                                      // last received
    std::uint16_t controlword = 0;                                     // last sent
    std::int8_t mode_display = 0;                  // 0x6061 as last received (0 = none yet)
    std::uint32_t device_type = 0;                 // 0x1000
    std::optional<std::uint32_t> supported_modes;  // 0x6502, when the drive has it

    std::int32_t position_counts = 0;            // raw 0x6064
    std::int64_t position_unwrapped_counts = 0;  // continuous count (angle history)
    double position_deg = 0;                     // unwrapped, continuous beyond 360
    double position_wrapped_deg = 0;             // [0, 360)
    std::int32_t velocity_counts_per_s = 0;      // raw 0x606C
    double velocity_deg_per_s = 0;
    MonotonicUs sample_us = 0;    // when the last position was sampled
    bool enabled = false;         // power state operation enabled
    bool target_reached = false;  // statusword bit 10
    bool homed = false;           // homing completed since start

    TurntableFault fault = TurntableFault::kNone;  // the first fault since the last reset
    std::array<char, 160> fault_message{};         // one line naming node, object, code
    MonotonicUs fault_us = 0;
    std::uint16_t emcy_code = 0;  // the EMCY that faulted (kEmergency)
    std::uint8_t emcy_error_register = 0;
    std::uint32_t sdo_abort_code = 0;  // kSdoAbort
    std::uint16_t sdo_index = 0;       // kSdoAbort / kSdoTimeout
    std::uint8_t sdo_sub = 0;

    // Counters since construction.
    std::uint64_t syncs_sent = 0;
    std::uint64_t tpdos_received = 0;
    std::uint64_t late_samples = 0;  // TPDO1s too long after their SYNC: not put in the history
    std::uint64_t emcy_received = 0;
    std::uint64_t send_failures = 0;
    std::uint64_t outbox_overflows = 0;  // frames or SDO jobs the master could not queue (never expected)

    bool faulted() const noexcept { return fault != TurntableFault::kNone; }
    const char* fault_text() const noexcept { return fault_message.data(); }
};

}  // namespace emask::drivers
