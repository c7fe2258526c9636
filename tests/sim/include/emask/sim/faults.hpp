// Named fault parameters of the simulated world (ArduPilot SITL style).
//
// Each fault is one documented parameter, set from the command line
// (`emask-sim --fault NAME=ARGS`) or at run time through the control socket
// (`emask-sim ctl fault NAME [ARGS]`). The virtual devices read them on every
// frame, request or tick, so a change applies at once. The catalogue below is
// the single source of the names, arguments and help texts (--help and
// docs/simulation.md are made from it).
#pragma once

#include <atomic>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/status.hpp"

namespace emask::sim {

class World;

struct Faults {
    // CAN
    std::atomic<double> can_drop_pct{0.0};       // frames lost on the bus, each direction, 0..100
    std::atomic<std::uint32_t> can_delay_ms{0};  // extra latency on every frame
    // drive
    std::atomic<bool> drive_heartbeat_stop{false};     // the drive stops producing heartbeats
    std::atomic<std::uint32_t> drive_fault_code{0};    // pending EMCY code (0 = none)
    std::atomic<std::uint32_t> drive_fault_serial{0};  // bumped on each drive.fault: the drive raises it once
    std::atomic<bool> drive_stall{
        false};  // the motor stops turning (following error), commands still answered
    // Modbus
    std::atomic<bool> modbus_timeout{false};         // the light controller stops answering
    std::atomic<double> modbus_crc_errors_pct{0.0};  // RTU replies with a corrupted CRC, 0..100
    std::atomic<std::uint32_t> modbus_exception_code{
        0};  // answer every request with this exception (0 = off)
    // light
    std::atomic<bool> light_overtemp{false};  // every channel reads over-temperature and shuts off
    // camera
    std::atomic<double> camera_drop_pct{0.0};                    // frames the sensor skips, 0..100
    std::atomic<std::uint32_t> camera_timestamp_jitter_us{0};    // ± uniform error on timestamps
    std::atomic<drivers::MonotonicUs> camera_stall_until_us{0};  // no frames until then
    // GPIO: when the start button press of gpio.button ends (0 = none); World::run_timers releases it
    std::atomic<drivers::MonotonicUs> button_release_at_us{0};
    // HID
    std::atomic<bool> hid_unplugged{false};         // the virtual cable is out
    std::atomic<std::uint32_t> hid_plug_serial{0};  // bumped on every unplug/replug
};

struct FaultInfo {
    std::string_view name;  // "can.drop"
    std::string_view args;  // "PCT" ("" for none)
    std::string_view help;  // one sentence
};

// Every fault, in a stable order.
std::span<const FaultInfo> fault_catalogue() noexcept;

// Applies one fault. `args` are the words after the name. Errors
// (kInvalidArgument): unknown name (the message lists the known ones), a
// wrong number of arguments, a value out of range (naming the range).
drivers::Status apply_fault(World& world, std::string_view name, std::span<const std::string> args);

// "can.drop 5" or "can.drop=5" split into name and args. Errors: empty text.
drivers::Status split_fault_text(std::string_view text, std::string& name, std::vector<std::string>& args);

// The current value of every fault as "name value" lines, for `ctl faults`.
std::vector<std::string> describe_faults(const World& world);

}  // namespace emask::sim
