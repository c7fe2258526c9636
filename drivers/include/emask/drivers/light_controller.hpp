// LightController: the emask light controller (channels coax, photo, line)
// driven over a ModbusLink, using the register map of emask_protocol_modbus
// (docs/protocol-modbus.md).
//
// What it adds on top of the link:
//  - bounded retries with exponential back-off per Modbus request, for
//    transient failures (timeout, CRC, malformed reply, link down, "server
//    busy"); other exception responses and refused values are not retried;
//  - a latched LightFault after N consecutive failed operations, which the
//    firmware reads with fault() and clears with reset_fault() once the
//    controller answers again. While latched, set_*() are refused and the
//    watchdog is no longer fed, so the controller's own watchdog switches the
//    lights off (fail-safe);
//  - the controller's communication watchdog: start() writes its timeout,
//    service(now) feeds it every feed period (a changing counter);
//  - range checks from the map's codecs (permille 0..1000, strobe width
//    1..1'000'000 us, ...). Board limits are the safety supervisor's job.
//
// Blocking: every call runs on the caller's thread. The worst case of one
// request is attempts x timeout_ms plus the back-offs between them (defaults:
// 3 x 200 ms + 20 + 40 ms = 660 ms). Threads: like its link, a controller
// belongs to one thread (the firmware's I/O thread).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/modbus_link.hpp"
#include "emask/drivers/status.hpp"
#include "emask/protocol/modbus/light_channel.hpp"
#include "emask/protocol/modbus/light_state.hpp"
#include "emask/protocol/modbus/register_map.hpp"
#include "emask/protocol/modbus/requests.hpp"

namespace emask::drivers {

using protocol::modbus::LightChannel;

struct LightControllerOptions {
    std::uint32_t timeout_ms = 200;          // per Modbus request, 1..60000
    std::uint32_t attempts = 3;              // tries per request, 1..10 (1 = no retry)
    std::uint32_t backoff_initial_ms = 20;   // before the 2nd try; doubles each time
    std::uint32_t backoff_max_ms = 200;      // ... up to this
    std::uint32_t fault_after_failures = 3;  // consecutive failed operations that latch a fault, >= 1
    // false: leave the controller's watchdog as it is (bring-up tools that
    // run briefly); start() then writes nothing and service() feeds nothing.
    bool manage_watchdog = true;
    // Written to the controller by start(): 0 = off, else 10..60000.
    std::uint32_t watchdog_timeout_ms = 1000;
    // How often service() feeds it; 0 = watchdog_timeout_ms / 3. Must be
    // shorter than the timeout.
    std::uint32_t watchdog_feed_period_ms = 0;
    // Refuse a controller whose device id register is not "LC" (0x4C43).
    bool check_device_id = true;
};

// Comms health since start().
struct LightCommsCounters {
    std::uint64_t requests = 0;  // Modbus requests sent, retries included
    std::uint64_t retries = 0;   // of which were retries
    std::uint64_t timeouts = 0;
    std::uint64_t crc_errors = 0;
    std::uint64_t bad_replies = 0;  // malformed or mismatched replies
    std::uint64_t exceptions = 0;   // exception responses
    std::uint64_t disconnects = 0;
    std::uint64_t reconnects = 0;
    std::uint64_t failed_operations = 0;  // calls that failed after their retries
    std::uint64_t watchdog_feeds = 0;     // successful feeds
};

// A latched communication fault.
struct LightFault {
    std::string reason;                 // the failure that latched it, naming URL and operation
    StatusCode code = StatusCode::kOk;  // its code (kTimeout, kProtocol, kDisconnected, ...)
    MonotonicUs since_us = 0;           // when it latched
    std::uint32_t consecutive_failures = 0;
};

// A status() snapshot.
struct LightStatus {
    protocol::modbus::ControllerSettings settings;  // read back: enable, intensity, strobe, watchdog
    protocol::modbus::ControllerStatus controller;  // device id, firmware, faults, temperatures
    LightCommsCounters comms;
    std::optional<LightFault> fault;

    const protocol::modbus::ChannelSettings& channel(LightChannel c) const noexcept {
        return settings.channel(c);
    }
    double temperature_c(LightChannel c) const noexcept {
        return protocol::modbus::temperature_0p1c_to_celsius(controller.channel(c).temperature_0p1c);
    }
    bool any_fault_bit() const noexcept;
};

class LightController {
public:
    // Validates options and map, checks the device id, reads the current
    // settings, then (if manage_watchdog) writes the watchdog timeout and
    // feeds once, continuing from the feed register's current value (only a
    // change of it restarts the controller's timer).
    // Errors: kInvalidArgument for bad options or a map validate() refuses
    // (naming the field); the link's errors (after retries) for the start-up
    // exchange; kProtocol when the device id is not an emask controller.
    static Expected<std::unique_ptr<LightController>> start(
        std::unique_ptr<ModbusLink> link, const LightControllerOptions& options = {},
        const protocol::modbus::RegisterMap& map = protocol::modbus::default_map());

    // Switch a channel on or off, keeping its other settings.
    Status set_enabled(LightChannel channel, bool enabled);
    // Intensity 0..1000 permille (kInvalidArgument above 1000, nothing sent).
    Status set_intensity(LightChannel channel, std::uint32_t intensity_permille);
    // Strobe mode and pulse width 1..1'000'000 us (kInvalidArgument outside).
    Status set_strobe(LightChannel channel, protocol::modbus::StrobeMode mode, std::uint32_t width_us);
    // All settings of a channel at once.
    Status set_channel(LightChannel channel, const protocol::modbus::ChannelSettings& settings);
    // Every channel off.
    Status all_off();
    // Every set_*() / all_off(): kBadState while a fault is latched; the
    // link's errors after retries; kInvalidArgument for out-of-range values.

    // Reads settings and status back. Allowed while a fault is latched.
    // Errors: the link's errors after retries; kProtocol when the controller
    // reports a value outside the map's range (e.g. a broken temperature
    // sensor), naming the field.
    Expected<LightStatus> status();

    // Call from the I/O loop, often compared to the feed period: feeds the
    // watchdog when a period has passed since the last successful feed.
    // After the link reconnected, first reads the settings back and writes
    // the watchdog timeout again (the controller may have rebooted with
    // defaults).
    // Errors: the feed's link errors; kBadState while a fault is latched (no
    // feed is sent).
    Status service(MonotonicUs now_us);

    // The latched fault, if any.
    const std::optional<LightFault>& fault() const noexcept { return fault_; }
    // Re-runs the start-up exchange (watchdog timeout, feed, settings read);
    // on success clears the fault. Errors: the exchange's errors (the fault
    // stays latched, with this reason).
    Status reset_fault();

    LightCommsCounters counters() const noexcept;
    const ModbusLink& link() const noexcept { return *link_; }
    const LightControllerOptions& options() const noexcept { return options_; }
    std::uint32_t feed_period_ms() const noexcept { return feed_period_ms_; }

    ~LightController();
    LightController(const LightController&) = delete;
    LightController& operator=(const LightController&) = delete;

private:
    struct ReadBuffers;
    struct Plans;
    LightController(std::unique_ptr<ModbusLink> link, const LightControllerOptions& options,
                    const protocol::modbus::RegisterMap& map, std::uint32_t feed_period_ms);

    Status bring_up();
    Status guard_writes() const;
    Status refresh_commanded();
    template <typename Change>
    Status update_channel(LightChannel channel, Change&& change);
    Status configure_watchdog(std::uint16_t current_feed, MonotonicUs now_us);
    Status feed(MonotonicUs now_us);
    Status read_settings(protocol::modbus::ControllerSettings& out);
    Status read_controller_status(protocol::modbus::ControllerStatus& out);
    Status apply(const protocol::modbus::WritePlan& plan);
    Status write_one(const protocol::modbus::ModbusWrite& write);
    Status read_plan(ReadBuffers& buffers);
    template <typename Call>
    Status with_retries(Call&& call);
    Status record(Status result);

    std::unique_ptr<ModbusLink> link_;
    LightControllerOptions options_;
    protocol::modbus::RegisterMap map_;
    std::uint32_t feed_period_ms_;
    std::unique_ptr<Plans> plans_;

    protocol::modbus::ControllerSettings commanded_{};  // last settings known to be on the controller
    bool commanded_valid_ = false;                      // false after a failed write: re-read first
    std::uint64_t seen_reconnects_ = 0;                 // link reconnects already configured for
    bool reconfigure_pending_ = false;                  // write the watchdog timeout again
    std::uint16_t feed_counter_ = 0;
    MonotonicUs next_feed_us_ = 0;  // when service() feeds next
    std::uint32_t consecutive_failures_ = 0;
    std::uint64_t retries_ = 0;
    std::uint64_t failed_operations_ = 0;
    std::uint64_t watchdog_feeds_ = 0;
    std::optional<LightFault> fault_;
};

}  // namespace emask::drivers
