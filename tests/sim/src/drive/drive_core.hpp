// DriveCore: the virtual drive's state and logic behind VirtualDrive.
//   drive_od.cpp      object dictionary (SDO and PDO access, remap rules)
//   drive_comm.cpp    NMT, SDO server, SYNC/PDOs, heartbeat, EMCY, faults
//   drive_motion.cpp  CiA 402 power state machine, modes, homing, physics step
// Internally positions are physical encoder counts (world angle × counts per
// radian, double); the dictionary shows them minus encoder_offset_ (homing
// moves that offset, never the table).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "emask/protocol/canopen/cia402.hpp"
#include "emask/protocol/canopen/nmt.hpp"
#include "emask/protocol/canopen/sdo_server.hpp"
#include "emask/sim/virtual_drive.hpp"
#include "table_physics.hpp"

namespace emask::sim {

namespace co = protocol::canopen;
namespace ds = protocol::canopen::cia402;

inline constexpr std::size_t kPdoCount = 4;
inline constexpr std::size_t kMapEntries = 8;

struct PdoState {
    std::uint32_t cob_id = 0x80000000U;  // sub 1 as stored
    std::uint8_t transmission_type = 255;
    std::uint16_t inhibit_100us = 0;  // TPDO only
    std::uint16_t event_timer_ms = 0;
    std::uint8_t map_count = 0;
    std::array<std::uint32_t, kMapEntries> map{};
    // run time
    std::uint8_t sync_count = 0;              // SYNCs since the last send (types 1..240)
    std::array<std::uint8_t, 8> last_data{};  // last sent (TPDO) for change detection
    std::uint8_t last_len = 0;
    bool sent_once = false;
    drivers::MonotonicUs last_send_us = 0;
    // RPDO: received, waiting for SYNC (synchronous types)
    bool pending = false;
    std::array<std::uint8_t, 8> pending_data{};
    bool length_error = false;  // EMCY 0x8210/0x8220 raised, not yet cleared by a good PDO

    bool valid() const noexcept { return (cob_id & 0x80000000U) == 0; }
    std::uint16_t can_id() const noexcept { return static_cast<std::uint16_t>(cob_id & 0x7FFU); }
};

// One queued frame with its send time (TPDOs after SYNC).
struct Scheduled {
    drivers::MonotonicUs due_us = 0;
    co::CanFrame frame{};
};

// Homing status (statusword bits 13/12/10): searching 0x0000, stopping
// (home found, still moving) 0x1000, attained 0x1400, error 0x2000/0x2400,
// interrupted / not started 0x0400.
enum class HomingPhase : std::uint8_t { kInterrupted, kSearching, kStopping, kAttained, kError };

struct HomingSegment {
    int direction = 1;          // +1 / -1
    bool fast = true;           // 0x6099:1 (else :2)
    bool wanted_active = true;  // ends when the switch becomes this while moving in `direction`
};

class DriveCore final : public co::ObjectDictionary {
public:
    DriveCore(World& world, const VirtualDriveOptions& options);

    void attach(CanSend send) { send_ = std::move(send); }
    void on_frame(const co::CanFrame& frame, drivers::MonotonicUs t_us);
    void tick(drivers::MonotonicUs now_us);

    // ObjectDictionary (SDO server).
    co::SdoAbortCode read(std::uint16_t index, std::uint8_t sub, protocol::MutableByteSpan out,
                          std::size_t& size) override;
    co::SdoAbortCode write(std::uint16_t index, std::uint8_t sub, protocol::ByteSpan value) override;

    // observation
    std::optional<co::NmtState> nmt_state() const noexcept {
        return on_bus_ ? std::optional<co::NmtState>(nmt_) : std::nullopt;
    }
    ds::PowerState power_state() const noexcept { return power_; }
    std::uint16_t statusword() const noexcept;
    std::uint16_t controlword() const noexcept { return controlword_; }
    std::int8_t mode_display() const noexcept { return mode_display_; }
    std::int32_t position_actual_counts() const noexcept;
    double encoder_offset_counts() const noexcept { return encoder_offset_; }
    double angle_deg() const noexcept;
    double velocity_deg_per_s() const noexcept;
    bool home_switch_active() const noexcept { return switch_at(physics_.position_counts()); }
    std::uint16_t last_error_code() const noexcept { return error_code_; }
    std::uint64_t emcy_sent() const noexcept { return emcy_sent_; }
    std::uint64_t heartbeats_sent() const noexcept { return heartbeats_sent_; }
    std::uint64_t tpdos_sent() const noexcept { return tpdos_sent_; }

private:
    // ---- object dictionary (drive_od.cpp)
    struct ObjectInfo {
        std::uint8_t size = 0;  // bytes; 0 = does not exist
        bool writable = false;
        bool tpdo = false;  // mappable into a TPDO
        bool rpdo = false;  // mappable into an RPDO
    };
    ObjectInfo info(std::uint16_t index, std::uint8_t sub) const noexcept;
    bool index_exists(std::uint16_t index) const noexcept;
    std::uint32_t get(std::uint16_t index, std::uint8_t sub) const noexcept;
    // Stores a value of the object's size; `from_pdo` skips the SDO-only checks.
    co::SdoAbortCode put(std::uint16_t index, std::uint8_t sub, std::uint32_t value);
    co::SdoAbortCode put_pdo_comm(PdoState& pdo, bool tpdo, std::uint8_t sub, std::uint32_t value);
    co::SdoAbortCode put_pdo_map(PdoState& pdo, bool tpdo, std::uint8_t sub, std::uint32_t value);
    co::SdoAbortCode check_map_entry(std::uint32_t entry, bool tpdo) const noexcept;
    std::size_t mapped_bytes(const PdoState& pdo) const noexcept;
    void reset_communication_objects();
    void reset_application_objects();

    // ---- communication (drive_comm.cpp)
    void power_on_or_reset(drivers::MonotonicUs now_us, bool application, std::uint32_t delay_us);
    void boot(drivers::MonotonicUs now_us);
    void set_nmt(co::NmtState state, drivers::MonotonicUs now_us);
    void on_nmt(const co::CanFrame& frame, drivers::MonotonicUs t_us);
    void on_sync(drivers::MonotonicUs t_us);
    void on_rpdo(std::size_t n, const co::CanFrame& frame, drivers::MonotonicUs t_us);
    void apply_rpdo(std::size_t n, const std::array<std::uint8_t, 8>& data);
    void on_heartbeat(const co::CanFrame& frame, drivers::MonotonicUs t_us);
    std::uint8_t pack_tpdo(const PdoState& pdo, std::array<std::uint8_t, 8>& out) const noexcept;
    void queue_tpdo(std::size_t n, drivers::MonotonicUs due_us);
    void service_timers(drivers::MonotonicUs now_us);
    void send(const co::CanFrame& frame);
    void send_emcy(std::uint16_t code, std::uint8_t error_register);
    void read_faults(drivers::MonotonicUs now_us);

    // ---- drive (drive_motion.cpp)
    void advance(drivers::MonotonicUs t_us);
    void physics_step(double dt_s);
    void process_controlword(std::uint16_t previous);
    void enter_operation_enabled();
    void raise_fault(std::uint16_t code);
    void apply_mode_change();
    void start_homing();
    void homing_step(double dt_s, double& v_ref_target, double& accel);
    bool switch_at(double physical_counts) const noexcept;
    std::uint16_t mode_bits() const noexcept;
    double ramp(double v, double target, double accel, double decel, double dt) const noexcept;
    double counts_from_deg(double deg) const noexcept { return deg * cpt_ / 360.0; }

    World& world_;
    VirtualDriveOptions opt_;
    double cpt_;
    CanSend send_;
    std::optional<co::SdoServer> sdo_;      // re-made at every communication reset
    drivers::MonotonicUs sdo_last_us_ = 0;  // last SDO request, for the server timeout
    std::array<std::uint8_t, 64> sdo_buffer_{};
    TablePhysics physics_;

    // time
    bool powered_on_ = false;
    drivers::MonotonicUs now_us_ = 0;
    drivers::MonotonicUs physics_us_ = 0;
    drivers::MonotonicUs last_truth_us_ = 0;
    bool truth_published_ = false;

    // NMT
    bool on_bus_ = false;  // false while booting / resetting
    bool first_boot_ = true;
    drivers::MonotonicUs boot_at_us_ = 0;
    bool reset_application_pending_ = false;
    co::NmtState nmt_ = co::NmtState::kPreOperational;

    // communication objects
    std::uint32_t sync_cob_id_ = 0x80;
    std::uint32_t cycle_period_us_ = 0;
    std::uint16_t heartbeat_ms_ = 0;
    std::uint32_t consumer_entry_ = 0;       // 0x1016:1
    std::uint8_t comm_error_behaviour_ = 0;  // 0x1029:1: 0 = to pre-op, 1 = no change, 2 = stopped
    std::array<PdoState, kPdoCount> rpdo_{};
    std::array<PdoState, kPdoCount> tpdo_{};
    std::uint8_t error_register_ = 0;
    std::array<std::uint32_t, 8> error_history_{};  // 0x1003, newest first
    std::uint8_t error_history_count_ = 0;

    // heartbeat
    drivers::MonotonicUs next_heartbeat_us_ = 0;
    bool consumer_active_ = false;  // armed by the first heartbeat of the monitored node
    bool consumer_timed_out_ = false;
    drivers::MonotonicUs consumer_last_us_ = 0;

    // scheduled frames
    std::array<Scheduled, 16> outbox_{};
    std::size_t outbox_count_ = 0;

    // faults
    std::uint32_t fault_serial_seen_ = 0;
    std::uint16_t error_code_ = 0;  // 0x603F

    // CiA 402
    ds::PowerState power_ = ds::PowerState::kNotReadyToSwitchOn;
    std::uint16_t controlword_ = 0;
    bool cw_dirty_ = false;          // 0x6040 written, not yet processed
    std::uint16_t cw_previous_ = 0;  // its value before the write
    std::int8_t mode_ = 0;           // 0x6060
    std::int8_t mode_display_ = 0;   // 0x6061
    std::int16_t quick_stop_option_ = 2;
    std::int16_t abort_connection_option_ = 1;  // 0x6007
    std::int32_t target_velocity_ = 0;          // 0x60FF, counts/s
    std::int32_t target_position_ = 0;          // 0x607A, counts (encoder frame)
    std::uint32_t profile_velocity_ = 0;        // 0x6081
    std::uint32_t profile_accel_ = 0;           // 0x6083
    std::uint32_t profile_decel_ = 0;           // 0x6084
    std::uint32_t quick_stop_decel_ = 0;        // 0x6085
    std::uint32_t following_window_ = 0;        // 0x6065, counts
    std::uint16_t following_timeout_ms_ = 0;    // 0x6066
    std::uint32_t position_window_ = 0;         // 0x6067, counts
    std::uint16_t position_window_ms_ = 0;      // 0x6068
    std::uint16_t velocity_window_ = 0;         // 0x606D, counts/s
    std::uint16_t velocity_window_ms_ = 0;      // 0x606E
    std::uint16_t velocity_threshold_ = 0;      // 0x606F, counts/s
    std::uint16_t velocity_threshold_ms_ = 0;   // 0x6070
    std::int32_t max_slippage_ = 0;             // 0x60F8, counts/s
    std::int32_t home_offset_ = 0;              // 0x607C, counts
    std::int8_t homing_method_ = 0;             // 0x6098
    std::uint32_t homing_speed_fast_ = 0;       // 0x6099:1
    std::uint32_t homing_speed_slow_ = 0;       // 0x6099:2
    std::uint32_t homing_accel_ = 0;            // 0x609A

    // motion state (physical counts)
    double encoder_offset_ = 0;
    double p_ref_ = 0;        // position demand (0x6062 + offset)
    double v_ref_ = 0;        // velocity demand
    double p_target_ = 0;     // PP target in use
    bool pp_active_ = false;  // a set-point is being travelled
    bool pp_buffered_ = false;
    double pp_buffer_ = 0;
    bool set_point_ack_ = false;
    double in_window_s_ = 0;        // PP: time within 0x6067
    double velocity_ok_s_ = 0;      // PV: time within 0x606D
    double speed_zero_s_ = 0;       // PV: time below 0x606F
    double error_beyond_s_ = 0;     // time with the following error / slippage beyond its window
    bool following_error_ = false;  // statusword bit 13 (PP/PV)
    double following_error_s_ = 0;  // how long bit 13 has been set
    bool pending_mode_change_ = false;
    // homing
    HomingPhase homing_ = HomingPhase::kInterrupted;
    std::array<HomingSegment, 3> homing_segments_{};
    std::size_t homing_segment_count_ = 0;
    std::size_t homing_segment_ = 0;
    double homing_travel_ = 0;
    bool switch_prev_ = false;

    // counters
    std::uint64_t emcy_sent_ = 0;
    std::uint64_t heartbeats_sent_ = 0;
    std::uint64_t tpdos_sent_ = 0;
};

}  // namespace emask::sim
