// Configuration of the turntable master (one CiA 402 drive on CAN).
//
// Every field carries its unit. Defaults suit the emask turntable: a drive
// at node 1 with 2^20 counts per table turn, a 10 ms SYNC, 100 ms heartbeats.
#pragma once

#include <cstdint>
#include <string_view>

#include "emask/drivers/angle_history.hpp"
#include "emask/drivers/status.hpp"

namespace emask::drivers {

// Which time a position sample is stamped with (see turntable.hpp).
enum class SampleTimestamp : std::uint8_t {
    kSync,     // the SYNC that made the drive sample (default: the drive samples at SYNC)
    kReceive,  // the TPDO's own receive time minus receive_latency_us
};

struct TurntableConfig {
    // --- nodes
    std::uint8_t node_id = 1;           // the drive, 1..127
    std::uint8_t master_node_id = 127;  // our heartbeat id, 1..127, != node_id

    // --- geometry
    std::uint32_t counts_per_turn = 1U << 20;  // drive position counts per table turn
    bool position_wraps_per_turn = false;      // the drive reports position modulo counts_per_turn

    // --- cycle and heartbeats
    std::uint32_t sync_period_us = 10'000;   // SYNC we produce; TPDOs come on every SYNC
    std::uint16_t drive_heartbeat_ms = 100;  // 0x1017 written to the drive
    std::uint16_t heartbeat_timeout_ms =
        300;  // our consumer: fault after this without one (> drive_heartbeat_ms)
    std::uint16_t master_heartbeat_ms = 100;  // our own heartbeat period
    std::uint16_t master_timeout_ms = 300;    // 0x1016:1 on the drive: it faults without ours (0 = off)

    // --- motion limits and profiles (degrees of the table)
    double max_velocity_deg_per_s = 90;      // spin() and goto velocity limit
    double acceleration_deg_per_s2 = 30;     // 0x6083 / 0x6084
    double profile_velocity_deg_per_s = 30;  // 0x6081, travel speed of goto()
    double in_position_window_deg = 0.05;    // goto() is done within this of the target
    double standstill_deg_per_s = 0.2;       // below this the table counts as stopped
    bool pp_change_immediately = true;       // set controlword bit 5 with bit 4 (some drives need it)

    // --- homing (mode 6)
    std::int8_t homing_method = 37;          // 0x6098; 37 = current position is home (no switch)
    double homing_speed_deg_per_s = 10;      // 0x6099:1 switch search
    double homing_zero_speed_deg_per_s = 2;  // 0x6099:2 zero search

    // --- timeouts
    std::uint32_t sdo_timeout_ms = 200;        // one SDO request
    std::uint8_t sdo_retries = 1;              // after a timeout, for configuration writes
    std::uint32_t boot_timeout_ms = 5'000;     // the drive must answer (boot-up or SDO) within this
    std::uint32_t state_timeout_ms = 2'000;    // a power state walk (enable, disable, fault reset)
    std::uint32_t mode_timeout_ms = 1'000;     // 0x6061 must confirm a 0x6060 write
    std::uint32_t set_point_timeout_ms = 500;  // statusword bit 12 must acknowledge a PP set-point
    std::uint32_t move_timeout_ms = 120'000;   // goto() must arrive within this
    std::uint32_t homing_timeout_ms = 60'000;  // homing must complete within this
    std::uint32_t pdo_timeout_us = 0;       // no TPDO for this long while running: fault (0 = 5 SYNC periods)
    std::uint8_t fault_reset_attempts = 3;  // bit-7 edges before a fault counts as persisting

    // --- start-up
    bool reset_communication_on_start = false;  // NMT 0x82 first (else NMT pre-op, then probe by SDO)

    // --- position samples and angle history
    SampleTimestamp sample_timestamp = SampleTimestamp::kSync;
    std::uint32_t max_tpdo_latency_us =
        0;  // a TPDO later than this after its SYNC is not sampled (0 = period/2)
    std::uint32_t receive_latency_us = 0;  // kReceive only: subtracted from the receive time
    std::size_t history_capacity = 4096;   // samples kept (40 s at 10 ms)
    AngleInterpolation interpolation = AngleInterpolation::kLinear;
    std::uint32_t max_extrapolation_us = 0;  // past the newest sample (0 = 2 SYNC periods)
    std::uint32_t max_gap_us = 0;            // bracketing samples further apart fail (0 = 5 SYNC periods)
};

// Checks ranges and consistency. Errors: kInvalidArgument naming the field,
// prefixed with `config_key` (e.g. "turntable"): "turntable.node_id = 0: must
// be 1..127".
Status validate(const TurntableConfig& config, std::string_view config_key = "turntable");

// The angle-history settings the config implies (defaults resolved).
AngleHistoryConfig angle_history_config(const TurntableConfig& config) noexcept;

}  // namespace emask::drivers
