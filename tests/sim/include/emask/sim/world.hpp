// The simulated world's shared state: what every virtual device publishes
// about the physical world and what the others read from it.
//
// Each virtual device (drive, light controller, GPIO, camera, HID bus) runs
// its own thread with its own poll loop and speaks a real protocol to the
// firmware. They meet here, and only here:
//   - the drive publishes the turntable's true angle as it moves;
//   - the light controller publishes each channel's state;
//   - the GPIO publishes output levels (with edge history, so the camera can
//     tell whether the strobe overlapped an exposure) and takes input levels
//     from tests and faults;
//   - the camera reads all of it at each frame's mid-exposure.
// Every member is thread-safe. Times are CLOCK_MONOTONIC microseconds, the
// same clock the firmware's drivers stamp with (docs/simulation.md).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string_view>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/protocol/modbus/light_channel.hpp"
#include "emask/protocol/modbus/values.hpp"
#include "emask/sim/faults.hpp"

namespace emask::sim {

using drivers::MonotonicUs;
using protocol::modbus::LightChannel;
using protocol::modbus::StrobeMode;

// ---- Turntable ------------------------------------------------------------

// The drive's physical state at one instant. Angle convention
// (docs/simulation.md): radians, unwrapped (it keeps counting past 2π),
// positive counter-clockwise seen from above, i.e. a right-handed rotation
// about the world +Y axis (up). Encoder counts grow with the angle.
struct TurntableSample {
    MonotonicUs t_us = 0;
    double angle_rad = 0.0;
    double velocity_rad_per_s = 0.0;
};

class TurntableTruth {
public:
    // Samples must come in time order (older ones are ignored).
    void publish(const TurntableSample& sample);
    TurntableSample latest() const;
    // The angle at `t_us`, linearly interpolated between the published
    // samples that bracket it; before the oldest kept sample, that sample's
    // angle; after the newest, extrapolated with its velocity.
    double angle_at_rad(MonotonicUs t_us) const;

private:
    static constexpr std::size_t kCapacity = 16384;  // ~16 s at a 1 kHz physics tick
    mutable std::mutex mutex_;
    std::array<TurntableSample, kCapacity> ring_{};
    std::size_t head_ = 0;  // next write position
    std::size_t size_ = 0;
};

// ---- Light controller -------------------------------------------------------

// One channel as the light controller model drives it.
struct LightChannelTruth {
    bool enabled = false;    // coil written by the master
    bool output_on = false;  // actually emitting when the GPIO enable allows:
                             // enabled, intensity > 0, no over-temperature or
                             // watchdog shutdown
    std::uint16_t intensity_permille = 0;
    StrobeMode strobe_mode = StrobeMode::kContinuous;
    std::uint32_t strobe_width_us = 0;
    std::uint16_t max_duty_permille = 1000;
    double temperature_c = 25.0;
    std::uint16_t fault_bits = 0;  // protocol::modbus::channel_fault
};

class LightTruth {
public:
    void set(LightChannel channel, const LightChannelTruth& state);
    LightChannelTruth get(LightChannel channel) const;

private:
    mutable std::mutex mutex_;
    std::array<LightChannelTruth, protocol::modbus::kLightChannelCount> channels_{};
};

// ---- GPIO lines ---------------------------------------------------------------

// The appliance's lines as the world sees them: physical levels (true = high).
// The sim board wires them active-high, so the firmware's logical "active"
// is a high level.
enum class SimLine : std::uint8_t {
    kEstop,            // input to the firmware: high = e-stop pressed
    kStartButton,      // input: high = pressed
    kStrobe,           // output from the firmware: the light controller's trigger input
    kLightEnable,      // output: power to the coax and photo channels
    kProjectorEnable,  // output: power to the line projector channel
    kStatusLed,        // output
};
inline constexpr std::size_t kSimLineCount = 6;
inline constexpr std::array<SimLine, kSimLineCount> kAllSimLines{
    SimLine::kEstop,       SimLine::kStartButton,     SimLine::kStrobe,
    SimLine::kLightEnable, SimLine::kProjectorEnable, SimLine::kStatusLed};

// The line names the virtual chip offers (board.toml uses them):
// "ESTOP", "START_BUTTON", "STROBE", "LIGHT_ENABLE", "PROJECTOR_ENABLE", "STATUS_LED".
const char* line_name(SimLine line) noexcept;
bool is_firmware_input(SimLine line) noexcept;  // e-stop, start button

struct LineEdge {
    MonotonicUs t_us = 0;
    bool level = false;  // the level after the edge
};

class GpioWorld {
public:
    using Listener = std::function<void(SimLine line, bool level, MonotonicUs t_us)>;

    bool level(SimLine line) const;
    // Sets a level at time t_us (a no-op if unchanged); records the edge and
    // calls the listeners (outside the lock). Inputs are set by tests and
    // faults, outputs by the virtual GPIO chip on behalf of the firmware.
    void set_level(SimLine line, bool level, MonotonicUs t_us);
    // The level at `t_us` from the edge history.
    bool level_at(SimLine line, MonotonicUs t_us) const;
    // Rising-edge times in [t0_us, t1_us) (oldest first; at most the kept history).
    std::vector<MonotonicUs> rising_edges(SimLine line, MonotonicUs t0_us, MonotonicUs t1_us) const;
    // Fraction of [t0_us, t1_us) the line was high, 0..1.
    double high_fraction(SimLine line, MonotonicUs t0_us, MonotonicUs t1_us) const;
    // Listeners are called for every change; add them before the devices start.
    void add_listener(Listener listener);

private:
    static constexpr std::size_t kHistory = 4096;
    struct History {
        bool initial_level = false;  // before the oldest kept edge
        std::array<LineEdge, kHistory> ring{};
        std::size_t head = 0;
        std::size_t size = 0;
    };
    mutable std::mutex mutex_;
    std::array<bool, kSimLineCount> level_{};
    std::array<History, kSimLineCount> history_{};
    std::vector<Listener> listeners_;
};

// ---- The world ------------------------------------------------------------------

class World {
public:
    explicit World(std::uint64_t seed) : seed_(seed) {}

    TurntableTruth turntable;
    LightTruth light;
    GpioWorld gpio;
    Faults faults;

    std::uint64_t seed() const noexcept { return seed_; }
    // A seed for one component's own random stream, so that adding a
    // component does not change the others' streams.
    std::uint64_t derive_seed(std::string_view component) const noexcept;

    // What fraction of the exposure window [t0_us, t1_us) `channel` emitted
    // light, times its intensity (0..1): 0 when the channel is off or its
    // power line (light_enable for coax/photo, projector_enable for line) is
    // low at mid-window; otherwise by strobe mode:
    //   continuous  the whole window;
    //   pulse       the overlap of [edge, edge + width] for each strobe rising
    //               edge (edges up to one width before t0 count);
    //   gated       the time the strobe line was high.
    double light_exposure(LightChannel channel, MonotonicUs t0_us, MonotonicUs t1_us) const;

    // Carries out timed world actions that are due (the end of a gpio.button
    // press). emask-sim calls it every few milliseconds.
    void run_timers(MonotonicUs now_us);

private:
    std::uint64_t seed_;
};

}  // namespace emask::sim
