// The light controller's behaviour without any transport: the settings the
// master wrote, the validation a real device applies to each request, the
// communication watchdog and the per-channel thermal model. Time is an
// argument (CLOCK_MONOTONIC us), so the model is deterministic given the
// request timeline and the GPIO edge history; the server thread feeds it its
// clock. Not thread-safe: it belongs to the server thread.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "emask/protocol/modbus/light_state.hpp"
#include "emask/protocol/modbus/register_map.hpp"
#include "emask/protocol/modbus/requests.hpp"
#include "emask/sim/virtual_light.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim {

class LightModel {
public:
    // Preconditions (checked by VirtualLight::start): map validates,
    // thermal constants in range.
    LightModel(const protocol::modbus::RegisterMap& map, const VirtualLightThermal& thermal,
               protocol::modbus::FirmwareVersion firmware, MonotonicUs start_us);

    // Runs the watchdog and the thermal model up to now_us (steps on the
    // fixed grid start + k * step_ms; a step's power is taken from the
    // settings at its start and the GPIO history over it). Times before the
    // last advance are ignored. `forced_overtemp` is the light.overtemp fault.
    void advance(MonotonicUs now_us, const GpioWorld& gpio, bool forced_overtemp);

    // Executes a write request (FC 5/6/15/16) at now_us, all or nothing.
    // Returns 0, or the Modbus exception code a real device answers (1
    // unsupported function, 2 unknown address / half a strobe width, 3 value
    // out of range or bad count). Call advance(now_us) first.
    std::uint8_t write(protocol::modbus::ModbusFunction function, std::uint16_t address,
                       std::span<const std::uint16_t> values, MonotonicUs now_us);
    // 0 or the exception code for a read request (FC 1..4).
    std::uint8_t check_read(protocol::modbus::ModbusFunction function, std::uint16_t address,
                            std::uint16_t count) const;

    const protocol::modbus::ControllerSettings& settings() const noexcept { return settings_; }
    // The input registers' contents now.
    protocol::modbus::ControllerStatus status() const;
    LightChannelTruth truth(LightChannel channel) const;
    double temperature_c(LightChannel channel) const { return temperature_c_[index_of(channel)]; }

    // When advance() next has something to do: the next grid step or the
    // watchdog deadline, whichever is first.
    MonotonicUs next_deadline_us() const noexcept;
    std::uint64_t watchdog_expiries() const noexcept { return watchdog_expiries_; }
    std::uint64_t overtemp_trips() const noexcept { return overtemp_trips_; }

private:
    bool output_on(std::size_t channel) const noexcept;
    double power(std::size_t channel, MonotonicUs t0_us, MonotonicUs t1_us, const GpioWorld& gpio) const;
    void step(MonotonicUs t0_us, MonotonicUs t1_us, const GpioWorld& gpio);
    void expire_watchdog(MonotonicUs at_us);

    protocol::modbus::RegisterMap map_;
    VirtualLightThermal thermal_;
    protocol::modbus::FirmwareVersion firmware_;
    MonotonicUs step_us_;
    MonotonicUs stepped_to_us_;         // the thermal state is valid at this time
    MonotonicUs now_us_;                // latest time seen
    MonotonicUs watchdog_deadline_us_;  // 0 = not armed
    bool watchdog_expired_ = false;     // device fault bit 1
    bool forced_overtemp_ = false;
    protocol::modbus::ControllerSettings settings_{};
    std::array<double, protocol::modbus::kLightChannelCount> temperature_c_{};
    std::array<bool, protocol::modbus::kLightChannelCount> tripped_{};
    std::uint64_t watchdog_expiries_ = 0;
    std::uint64_t overtemp_trips_ = 0;
};

}  // namespace emask::sim
