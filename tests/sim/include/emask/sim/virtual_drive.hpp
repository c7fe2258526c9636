// The virtual CiA 402 turntable drive: a CANopen node (CiA 301 NMT, SDO,
// SYNC-driven PDOs, heartbeat producer and consumer, EMCY) running the CiA 402
// power state machine with profile velocity (3), profile position (1) and
// homing (6) on a home switch, over a physical model of the table with a
// person standing on it (velocity loop with lag and a torque limit, speed
// ripple over the angle, random stutter, encoder quantisation).
//
// It is a CanNode (can_node.hpp): pure and single-threaded, all time passed
// in, frames out through the CanSend callback. The bus hub (or a test
// adapter) calls on_frame() for every frame and tick() at least every 1 ms.
// Every tick publishes the table's true state to world.turntable and reads
// the drive.* faults from world.faults. Behaviour, object dictionary, PDO
// defaults, physics equations and faults: docs/sim/drive.md.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/status.hpp"
#include "emask/protocol/canopen/cia402.hpp"
#include "emask/protocol/canopen/nmt.hpp"
#include "emask/sim/can_node.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim {

struct VirtualDriveOptions {
    // --- CANopen identity
    std::uint8_t node_id = 1;                  // 1..127
    std::uint32_t counts_per_turn = 1U << 20;  // encoder counts per table turn (0x608F:1)
    std::uint32_t vendor_id = 0x00000E5A;      // 0x1018:1 (not a registered CiA vendor id)
    std::uint32_t product_code = 0x00000402;   // 0x1018:2
    std::uint32_t revision = 0x00010000;       // 0x1018:3
    std::uint32_t serial = 1;                  // 0x1018:4

    // --- boot
    // false: power-on at the first call; boot-up (0x700+n, 0x00) follows after
    // boot_delay_us, then pre-operational. true: the drive booted before the
    // master started listening: pre-operational at once, no boot-up frame.
    bool already_booted = false;
    std::uint32_t boot_delay_us = 50'000;    // power-on -> boot-up
    std::uint32_t reset_delay_us = 20'000;   // NMT reset node / communication -> boot-up
    std::uint16_t default_heartbeat_ms = 0;  // 0x1017 after boot (0 = off until the master sets it)
    std::uint32_t tpdo_delay_us = 200;       // SYNC -> first TPDO on the wire (sampling is at SYNC)
    std::uint32_t tpdo_gap_us = 0;           // between consecutive TPDOs of one SYNC

    // --- physics (docs/sim/drive.md "Physics")
    double initial_angle_deg = 0.0;          // world angle at power-on
    double max_velocity_deg_per_s = 180.0;   // motor speed limit (commands are clamped; status bit 11)
    double max_accel_deg_per_s2 = 720.0;     // torque limit / inertia: |dω/dt| never exceeds this
    double velocity_time_constant_s = 0.02;  // τ of the velocity loop with table + person (first-order lag)
    double position_gain_per_s = 0.0;        // position loop Kp (0 = 1/(4τ), critically damped)
    double coast_decel_deg_per_s2 = 60.0;    // friction deceleration with the motor unpowered
    double ripple_pct = 1.0;                 // speed ripple amplitude, % of the commanded speed (0..50)
    double ripple_cycles_per_turn = 3.0;     // ripple periods per table turn (cogging, eccentric load)
    double ripple_phase_deg = 0.0;           // phase of the ripple at angle 0
    double stutter_rate_per_s = 0.2;         // mean rate of stutter events while moving (Poisson; 0 = off)
    double stutter_depth_pct = 30.0;    // deepest speed dip of a stutter, % (each event: 50..100 % of it)
    double stutter_duration_ms = 80.0;  // length of one stutter (sin² dip)

    // --- home switch (a cam on the table, repeating every turn)
    double home_switch_start_deg = 90.0;  // its negative edge (world angle mod 360): methods 19/20 home here
    double home_switch_width_deg = 5.0;   // angular width, > 0 and < 360

    // --- faults
    // A following error (statusword bit 13) that lasts this long makes the
    // drive fault with EMCY 0x8611 (after 0x6066 has already elapsed).
    std::uint32_t following_error_fault_ms = 1'000;

    // --- truth
    std::uint32_t truth_period_us = 1'000;  // at most this between world.turntable samples
};

// Errors: kInvalidArgument naming the option and its range.
drivers::Status validate(const VirtualDriveOptions& options);

class DriveCore;

class VirtualDrive final : public CanNode {
public:
    // A drive powered on at the first on_frame()/tick(). Its random streams
    // come from world.derive_seed("drive"). Errors: validate(options).
    static drivers::Expected<std::unique_ptr<VirtualDrive>> create(World& world,
                                                                   const VirtualDriveOptions& options);
    ~VirtualDrive() override;
    VirtualDrive(const VirtualDrive&) = delete;
    VirtualDrive& operator=(const VirtualDrive&) = delete;

    // CanNode.
    void attach(CanSend send) override;
    void on_frame(const CanFrame& frame, drivers::MonotonicUs t_us) override;
    void tick(drivers::MonotonicUs now_us) override;

    // ---- observation (tests, emask-sim ctl)
    // nullopt while powering on or resetting (the node is not on the bus yet).
    std::optional<protocol::canopen::NmtState> nmt_state() const noexcept;
    protocol::canopen::cia402::PowerState power_state() const noexcept;
    std::uint16_t statusword() const noexcept;
    std::uint16_t controlword() const noexcept;
    std::int8_t mode_display() const noexcept;
    std::int32_t position_actual_counts() const noexcept;  // 0x6064 now
    // Encoder count (unquantised) of world angle 0: 0x6064 = floor(angle counts - this).
    double encoder_offset_counts() const noexcept;
    double angle_deg() const noexcept;  // true world angle
    double velocity_deg_per_s() const noexcept;
    bool home_switch_active() const noexcept;
    std::uint16_t last_error_code() const noexcept;  // 0x603F
    std::uint64_t emcy_sent() const noexcept;
    std::uint64_t heartbeats_sent() const noexcept;
    std::uint64_t tpdos_sent() const noexcept;

private:
    explicit VirtualDrive(std::unique_ptr<DriveCore> core);
    std::unique_ptr<DriveCore> core_;
};

}  // namespace emask::sim
