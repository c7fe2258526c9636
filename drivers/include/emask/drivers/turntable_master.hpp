// TurntableMaster: the CiA 402 master for the turntable drive as a pure state
// machine (PX4 style). It owns no bus, no clock and no thread: it consumes
// timestamped frames (on_rx) and time (tick), and emits frames (pop_frame).
// Turntable (turntable.hpp) is the thin loop that connects it to a CanBus;
// tests drive it the same way over the in-memory bus.
//
// Bring-up (start, or enable after a failure):
//   1. our heartbeat (master_node_id) starts: the drive's 0x1016 watches it;
//   2. NMT pre-operational to the drive (or reset communication, then wait
//      for its boot-up), then SDO reads of 0x1000 until it answers: a drive
//      that booted before us never sends boot-up again, so we do not wait
//      for one;
//   3. the SDO writes of protocol::canopen::drive_setup_writes() in order
//      (PDO remap, TPDO3/4 + RPDO3/4 off, 0x1017, 0x1016:1), then 0x6083,
//      0x6084, 0x6081; our heartbeat consumer arms when 0x1017 is acknowledged;
//   4. SYNC every sync_period_us, NMT start; the first TPDO1 means running.
//
// Every cycle: SYNC -> the drive samples and sends TPDO1 (statusword,
// position) and TPDO2 (velocity, 0x6061) -> on TPDO1 we compute the next
// controlword and send RPDO1 (profile velocity) or RPDO2 (position / homing),
// applied by the drive at the next SYNC. Until a command is given the master
// is passive: it sends no RPDO, so `status` never changes the drive.
//
// Position samples are stamped with the SYNC that made the drive sample
// them (our own SYNC echo if the bus delivers it, else our send time), not
// with the TPDO's receive time, which adds the drive's response time and the
// TPDO's wait for the bus (hundreds of µs, jittery). See angle_history.hpp.
//
// Faults (status().fault): the first one is kept with a one-line message;
// motion stops (quick stop when the drive can still act on it). A
// communication fault (heartbeat lost, node reset, bus-off, ...) stops our
// SYNC and heartbeat too, so the drive's own consumer reacts. Nothing resets
// by itself: enable() or fault_reset() are explicit.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "emask/drivers/angle_history.hpp"
#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/status.hpp"
#include "emask/drivers/turntable_config.hpp"
#include "emask/drivers/turntable_status.hpp"
#include "emask/protocol/canopen/cia402.hpp"
#include "emask/protocol/canopen/sdo_client.hpp"

namespace emask::drivers {

class TurntableMaster {
public:
    // Precondition: validate(config) succeeded (Turntable checks it).
    explicit TurntableMaster(const TurntableConfig& config);

    const TurntableConfig& config() const noexcept { return config_; }

    // ---- commands: take effect through the frames emitted afterwards;
    // progress shows in status().activity, failures in status().fault.

    // Begins bring-up. Ok (no-op) while already starting or running.
    Status start(MonotonicUs now);
    // Walks to operation enabled from any state, resetting a fault with bit-7
    // edges (fault_reset_attempts at most); clears a recorded fault and
    // restarts bring-up if communication had failed.
    Status enable(MonotonicUs now);
    // Shutdown (0x06): motor unpowered, ready to switch on.
    Status disable(MonotonicUs now);
    // Profile velocity at deg_per_s (signed). Errors: kInvalidArgument beyond
    // max_velocity_deg_per_s; kBadState when not enabled (enable() first) or
    // faulted; kUnsupported when 0x6502 lacks profile velocity.
    Status spin(MonotonicUs now, double deg_per_s);
    // Profile position to the absolute angle `deg` (the drive's count frame,
    // unwrapped). Errors as spin(), kInvalidArgument when it does not fit i32.
    Status move_to(MonotonicUs now, double deg);
    // Homing with homing_method. Errors as spin().
    Status home(MonotonicUs now);
    // Ramp to standstill and hold, staying enabled. Errors: kBadState when not
    // enabled.
    Status stop(MonotonicUs now);
    // CiA 402 quick stop (controlword 0x02). Errors: kBadState before bring-up.
    Status quick_stop(MonotonicUs now);
    // Clears the recorded fault; a drive in fault gets bit-7 edges and ends in
    // switch on disabled. Restarts bring-up if communication had failed.
    Status fault_reset(MonotonicUs now);

    // ---- I/O
    void on_rx(const CanRx& rx);
    void tick(MonotonicUs now);
    // The loop could not send or receive: kDisconnected (bus-off, interface
    // down) is a communication fault; others are counted only.
    void on_bus_error(const Status& status, MonotonicUs now);
    bool pop_frame(CanFrame& out) noexcept;
    std::size_t pending_frames() const noexcept { return out_count_; }
    // When tick() next has something to do (UINT64_MAX: nothing scheduled).
    MonotonicUs next_deadline_us() const noexcept;
    // The ids to pass to CanBus::set_filters (SYNC for our own echo, and the
    // drive's EMCY, TPDO1, TPDO2, SDO response, heartbeat).
    std::span<const std::uint32_t> filter_ids() const noexcept { return filter_ids_; }

    // ---- state
    const TurntableStatus& status() const noexcept { return st_; }
    // The table angle at `timestamp_us` (bus clock); see AngleHistory::at().
    AngleAt angle_at(MonotonicUs timestamp_us) const noexcept { return history_.at(timestamp_us); }
    const AngleHistory& history() const noexcept { return history_; }
    // The last EMCYs, oldest first (at most 8).
    std::size_t emcy_count() const noexcept { return emcy_count_; }
    const EmcyRecord& emcy(std::size_t i) const noexcept;
    // True once no command is in progress (activity idle or spinning).
    bool settled() const noexcept;

private:
    enum class PowerTarget : std::uint8_t { kNone, kEnabled, kReady, kDisabled, kQuickStop, kFaultReset };
    enum class Motion : std::uint8_t { kNone, kVelocity, kPosition, kHoming };
    enum class JobTag : std::uint8_t { kProbe, kSupportedModes, kSetup, kParam, kModeWrite, kHomingParam };
    struct SdoJob {
        bool read = false;
        std::uint16_t index = 0;
        std::uint8_t sub = 0;
        std::uint8_t size = 0;
        std::array<std::uint8_t, 4> value{};
        bool optional = false;
        JobTag tag = JobTag::kParam;
        std::uint8_t attempt = 0;  // retries after timeouts so far
    };

    // bring-up
    void begin_probe(MonotonicUs now);
    void begin_configuration(MonotonicUs now);
    void finish_configuration(MonotonicUs now);
    // SDO
    bool queue_job(const SdoJob& job, bool front = false);
    void queue_write(std::uint16_t index, std::uint8_t sub, std::uint8_t size, std::uint32_t value,
                     JobTag tag, bool optional = false);
    void pump_sdo(MonotonicUs now);
    void on_sdo_frame(const CanFrame& frame, MonotonicUs now);
    void on_job_done(const SdoJob& job, std::size_t size, MonotonicUs now);
    void on_job_failed(const SdoJob& job, protocol::canopen::SdoAbortCode code, bool timeout,
                       MonotonicUs now);
    // received
    void on_heartbeat(const CanFrame& frame, MonotonicUs t);
    void on_emcy(const CanFrame& frame, MonotonicUs t);
    void on_tpdo1(const CanFrame& frame, MonotonicUs t);
    void on_tpdo2(const CanFrame& frame, MonotonicUs t);
    void on_can_error(const CanError& error, MonotonicUs t);
    // cycle
    void run_cycle(MonotonicUs now);
    std::uint16_t power_bits(MonotonicUs now);
    std::uint16_t fault_reset_bits(MonotonicUs now);
    void check_mode(MonotonicUs now);
    std::uint16_t motion_bits(MonotonicUs now, bool& use_rpdo2, std::int32_t& value);
    void send_rpdo(bool rpdo2, std::uint16_t controlword, std::int32_t value);
    void request_mode(protocol::canopen::cia402::OperationMode mode, MonotonicUs now);
    bool standstill() const noexcept;
    // faults and commands
    void fault(TurntableFault reason, MonotonicUs now, const char* format, ...)
        __attribute__((format(printf, 4, 5)));
    void communication_failed();
    Status check_motion_allowed(protocol::canopen::cia402::OperationMode mode, const char* what) const;
    void set_target(PowerTarget target, TurntableActivity activity, MonotonicUs now);
    void emit(const CanFrame& frame) noexcept;
    std::int32_t deg_to_counts_clamped(double deg) const noexcept;

    TurntableConfig config_;
    AngleHistory history_;
    TurntableStatus st_;
    std::array<std::uint32_t, 6> filter_ids_{};

    // outgoing frames
    std::array<CanFrame, 32> out_{};
    std::size_t out_head_ = 0;
    std::size_t out_count_ = 0;

    // SDO
    protocol::canopen::SdoClient sdo_;
    std::array<SdoJob, 64> jobs_{};
    std::size_t job_head_ = 0;
    std::size_t job_count_ = 0;
    std::optional<SdoJob> active_job_;
    std::array<std::uint8_t, 8> sdo_buffer_{};
    MonotonicUs sdo_deadline_us_ = 0;

    // timers
    bool heartbeat_producing_ = false;
    MonotonicUs next_heartbeat_us_ = 0;
    bool sync_running_ = false;
    MonotonicUs next_sync_us_ = 0;
    std::array<MonotonicUs, 4> sync_times_{};  // newest at sync_index_
    std::size_t sync_index_ = 0;
    std::size_t sync_known_ = 0;
    bool consumer_armed_ = false;
    MonotonicUs consumer_deadline_us_ = 0;
    MonotonicUs phase_deadline_us_ = 0;
    MonotonicUs last_tpdo_us_ = 0;

    // power state machine
    PowerTarget target_ = PowerTarget::kNone;
    MonotonicUs target_since_us_ = 0;
    bool enabled_reached_ = false;
    std::uint16_t last_cw_ = 0;
    std::uint8_t reset_edges_ = 0;
    MonotonicUs reset_edge_us_ = 0;  // when bit 7 last rose

    // motion
    Motion motion_ = Motion::kNone;
    bool halting_ = false;
    MonotonicUs motion_since_us_ = 0;
    std::int32_t spin_counts_per_s_ = 0;
    std::int32_t move_target_counts_ = 0;
    std::int32_t hold_target_counts_ = 0;
    std::optional<protocol::canopen::cia402::OperationMode> want_mode_;
    bool mode_ready_ = false;
    bool mode_write_acked_ = false;
    MonotonicUs mode_since_us_ = 0;
    protocol::canopen::cia402::PpPhase pp_phase_ = protocol::canopen::cia402::PpPhase::kIdle;
    bool set_point_taken_ = false;
    MonotonicUs set_point_since_us_ = 0;
    bool homing_params_pending_ = false;
    int homing_cycles_ = -1;  // cycles since the bit-4 edge; -1 = edge not sent, -2 = low cycle sent
    int standstill_cycles_ = 0;

    // EMCY log
    std::array<EmcyRecord, 8> emcy_{};
    std::size_t emcy_count_ = 0;
    std::size_t emcy_next_ = 0;
};

}  // namespace emask::drivers
