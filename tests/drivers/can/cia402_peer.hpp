// A scripted CiA 402 drive on the in-memory CAN bus, for the turntable tests.
//
// It answers SDO from an object dictionary through the protocol's SdoServer,
// enforces the CiA 301 PDO remap rules the way CANopenNode does (so a wrong
// write order aborts), packs its TPDOs from whatever mapping the master
// installed, runs NMT, heartbeat producer and consumer, a CiA 402 power state
// machine, profile velocity / position / homing with a simple motion model,
// and emits EMCY on command. Its position can instead follow a script of
// time, for the angle accuracy tests.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "emask/drivers/can_bus_memory.hpp"
#include "emask/protocol/canopen/cia402.hpp"
#include "emask/protocol/canopen/nmt.hpp"
#include "emask/protocol/canopen/sdo_server.hpp"

namespace emask::drivers::testing {

namespace ds = emask::protocol::canopen::cia402;

struct PeerOptions {
    std::uint8_t node = 1;
    std::uint8_t master_node = 127;
    // Already running when the test starts (no boot-up frame), in this NMT state.
    bool booted = true;
    protocol::canopen::NmtState initial_nmt = protocol::canopen::NmtState::kOperational;
    MonotonicUs boot_at_us = 0;                // when !booted: send boot-up then
    MonotonicUs reset_boot_delay_us = 20'000;  // NMT reset -> boot-up
    ds::PowerState initial_power = ds::PowerState::kSwitchOnDisabled;
    std::int8_t initial_mode = 0;
    std::uint32_t device_type = 0x00020192;
    std::uint32_t supported_modes = 0x25;  // PP, PV, HM
    std::uint32_t counts_per_turn = 1U << 20;
    bool position_wraps_per_turn = false;  // report position modulo counts_per_turn
    double initial_position_counts = 0;
    MonotonicUs tpdo_delay_us = 200;   // SYNC -> TPDO
    std::uint32_t tpdo_jitter_us = 0;  // uniformly added, 0..jitter
    int mode_change_syncs = 1;         // 0x6060 -> 0x6061, in SYNCs (<0: never)
    int homing_syncs = 20;
    bool homing_fails = false;
    double home_position_counts = 0;
    bool sticky_fault = false;           // a fault reset does not clear it
    std::int16_t quick_stop_option = 6;  // 0x605A: 6 stay in quick stop active, 2 -> switch on disabled
    int ack_visible_after_enable = 0;    // statusword bit 12 shows this many SYNCs after enable (PP pitfall)
    bool answer_sdo = true;
    std::uint16_t missing_object = 0;  // an index the dictionary lacks (0 = none)
    std::uint32_t seed = 1;
};

struct SdoWriteRecord {
    std::uint16_t index;
    std::uint8_t sub;
    std::uint32_t value;
    std::size_t size;
    MonotonicUs t_us;
};

struct SetPointRecord {
    MonotonicUs t_us;
    std::int32_t target_counts;  // 0x607A as it was in the RPDO that carried the bit-4 edge
    bool target_in_same_frame;   // that RPDO also mapped 0x607A
};

class Cia402Peer final : public protocol::canopen::ObjectDictionary {
public:
    Cia402Peer(MemoryCanNetwork& network, const PeerOptions& options);

    // Handle everything received up to now, send what is due.
    void service();

    // ---- scripting
    // Position (counts, unbounded double) as a function of the SYNC time.
    void set_motion_script(std::function<double(MonotonicUs)> position_counts) {
        script_ = std::move(position_counts);
    }
    void stop_heartbeat() { heartbeat_stopped_ = true; }
    void go_silent() { silent_ = true; }  // no frames at all from now on (power loss)
    void emit_emcy(std::uint16_t code, std::uint8_t error_register);
    // EMCY + fault reaction active -> fault.
    void inject_fault(std::uint16_t code);
    void reboot();  // boot-up, pre-operational, communication objects back to defaults

    // ---- observation
    protocol::canopen::NmtState nmt() const { return nmt_; }
    ds::PowerState power() const { return power_; }
    std::int8_t mode_display() const { return mode_display_; }
    double position_counts() const { return position_; }
    double velocity_counts_per_s() const { return velocity_; }
    std::uint16_t statusword() const;
    std::uint16_t last_controlword() const { return controlword_; }
    const std::vector<SdoWriteRecord>& sdo_writes() const { return writes_; }
    const std::vector<SetPointRecord>& set_points() const { return set_points_; }
    int fault_reset_edges() const { return reset_edges_; }
    int min_bit7_low_syncs_before_edge() const { return min_low_syncs_; }
    MonotonicUs last_heartbeat_us() const { return last_heartbeat_us_; }
    std::uint32_t od_u32(std::uint16_t index, std::uint8_t sub) const;
    int syncs() const { return syncs_; }
    int pdo_length_errors() const { return pdo_length_errors_; }

    // ObjectDictionary (the SdoServer calls these).
    protocol::canopen::SdoAbortCode read(std::uint16_t index, std::uint8_t sub, protocol::MutableByteSpan out,
                                         std::size_t& size) override;
    protocol::canopen::SdoAbortCode write(std::uint16_t index, std::uint8_t sub,
                                          protocol::ByteSpan value) override;

private:
    struct Entry {
        std::uint32_t value = 0;
        std::uint8_t size = 4;  // bytes
        bool writable = true;
        bool mappable = false;
    };
    static std::uint32_t key(std::uint16_t index, std::uint8_t sub) {
        return (static_cast<std::uint32_t>(index) << 8) | sub;
    }
    void define(std::uint16_t index, std::uint8_t sub, std::uint8_t size, std::uint32_t value, bool writable,
                bool mappable = false);
    void reset_communication_objects();
    void reset_application();
    void erase_missing();
    void send(const CanFrame& frame);
    void schedule(const CanFrame& frame, MonotonicUs at);
    void on_frame(const CanRx& rx);
    void on_nmt(const CanFrame& frame);
    void on_sync(MonotonicUs t);
    void on_rpdo(int number, const CanFrame& frame);
    void step_state_machine();
    void step_motion(double dt_s, MonotonicUs t);
    void send_tpdos(MonotonicUs t);
    std::int32_t reported_position() const;
    bool pdo_valid(std::uint16_t comm_index) const;
    protocol::canopen::SdoAbortCode check_pdo_write(std::uint16_t index, std::uint8_t sub,
                                                    std::uint32_t value);
    std::uint32_t get(std::uint16_t index, std::uint8_t sub = 0) const;
    void set(std::uint16_t index, std::uint8_t sub, std::uint32_t value);

    MemoryCanNetwork& network_;
    std::unique_ptr<MemoryCanBus> bus_;
    PeerOptions opt_;
    std::map<std::uint32_t, Entry> od_;
    std::array<std::uint8_t, 64> sdo_buffer_{};
    protocol::canopen::SdoServer server_;
    std::mt19937 rng_;

    bool booted_;
    bool silent_ = false;
    bool heartbeat_stopped_ = false;
    protocol::canopen::NmtState nmt_;
    std::optional<MonotonicUs> boot_up_at_;
    MonotonicUs next_heartbeat_us_ = 0;
    MonotonicUs last_heartbeat_us_ = 0;
    MonotonicUs last_master_heartbeat_us_ = 0;
    bool master_seen_ = false;
    std::deque<std::pair<MonotonicUs, CanFrame>> scheduled_;

    // RPDO data waiting for the next SYNC (synchronous RPDOs).
    struct PendingRpdo {
        std::vector<std::pair<std::uint32_t, std::uint32_t>> values;  // key -> value
        bool has_target_position = false;
    };
    std::optional<PendingRpdo> pending_rpdo_;

    // drive
    ds::PowerState power_;
    std::uint16_t controlword_ = 0;
    std::uint16_t prev_controlword_ = 0;
    int low_syncs_ = 0;
    int min_low_syncs_ = 1 << 30;
    int reset_edges_ = 0;
    std::int8_t mode_display_;
    std::optional<std::int8_t> pending_mode_;
    int pending_mode_syncs_ = 0;
    double position_ = 0;
    double velocity_ = 0;
    std::function<double(MonotonicUs)> script_;
    bool fault_active_ = false;
    MonotonicUs fault_reaction_until_us_ = 0;
    std::uint16_t fault_code_ = 0;
    int syncs_ = 0;
    MonotonicUs last_sync_us_ = 0;
    bool target_reached_ = false;
    // PP
    bool set_point_ack_ = false;
    bool pp_moving_ = false;
    double pp_target_ = 0;
    bool last_rpdo_had_target_ = false;
    int ack_after_enable_syncs_ = 0;
    // HM
    enum class Homing { kIdle, kRunning, kDone, kError } homing_ = Homing::kIdle;
    int homing_left_ = 0;
    int pdo_length_errors_ = 0;
    std::vector<SdoWriteRecord> writes_;
    std::vector<SetPointRecord> set_points_;
};

}  // namespace emask::drivers::testing
