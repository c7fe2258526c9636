// LightHealth: what emaskd knows about its light controller, and how a
// status() reading turns into it. Pure (no I/O), so it is tested without a
// controller; the worker (light_worker.hpp) keeps one and publishes changes.
#pragma once

#include <cstdint>
#include <string>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/light_controller.hpp"
#include "emask/protocol/modbus/light_state.hpp"

namespace emask::firmware::daemon {

struct LightHealth {
    bool connected = false;         // the controller answered the last exchange (start-up or status poll)
    bool overtemp = false;          // any channel reports over-temperature (-> fault::kLightOvertemp)
    bool controller_fault = false;  // any other channel/device fault bit, incl. unknown bits and
                                    // watchdog_expired (-> fault::kLightFault)
    bool comms_fault = false;       // LightController fault latched or start-up failed: not answering
                                    // (-> fault::kLightTimeout)
    std::string reason;             // one line naming the URL and what is wrong; "" when healthy
    double max_temperature_c = 0;   // hottest channel at the last status poll, degC
    protocol::modbus::ControllerSettings settings;  // as last read back
    drivers::LightCommsCounters comms;
    drivers::MonotonicUs updated_us = 0;  // when this snapshot was taken (CLOCK_MONOTONIC)

    bool healthy() const noexcept { return connected && !overtemp && !controller_fault && !comms_fault; }
    std::uint32_t fault_bits() const noexcept;  // protocol::hid::fault bits for the above
};
// Takes a successful status() reading into `health`: connected, overtemp,
// controller_fault, max temperature, settings, comms counters, updated_us,
// and the reason naming `url` and every fault bit set ("" when none).
// comms_fault is left as it is (a reading means the controller answered,
// but whether the driver's latch is set is the caller's to say).
void take_status(LightHealth& health, const drivers::LightStatus& status, const std::string& url,
                 drivers::MonotonicUs now_us);

// The fields a kHealthChanged event is posted for: the booleans and the
// reason (not temperatures, counters or settings, which change all the time).
bool same_condition(const LightHealth& a, const LightHealth& b) noexcept;

}  // namespace emask::firmware::daemon
