#include "light_model.hpp"

#include <algorithm>
#include <cmath>

namespace emask::sim {

namespace pm = protocol::modbus;

namespace {

bool is_register_write(pm::ModbusFunction fc) noexcept {
    return fc == pm::ModbusFunction::kWriteSingleRegister ||
           fc == pm::ModbusFunction::kWriteMultipleRegisters;
}

bool covers(std::uint16_t address, std::size_t count, std::uint32_t field) noexcept {
    return address <= field && field < static_cast<std::uint32_t>(address) + count;
}

// The power line that feeds a channel on the emask board (world.hpp).
SimLine power_line(std::size_t channel) noexcept {
    return channel == pm::index_of(LightChannel::kLine) ? SimLine::kProjectorEnable : SimLine::kLightEnable;
}

}  // namespace

LightModel::LightModel(const pm::RegisterMap& map, const VirtualLightThermal& thermal,
                       pm::FirmwareVersion firmware, MonotonicUs start_us)
    : map_(map),
      thermal_(thermal),
      firmware_(firmware),
      step_us_(static_cast<MonotonicUs>(thermal.step_ms) * 1000U),
      stepped_to_us_(start_us),
      now_us_(start_us),
      watchdog_deadline_us_(0) {
    temperature_c_.fill(thermal.ambient_c);
}

bool LightModel::output_on(std::size_t c) const noexcept {
    const pm::ChannelSettings& s = settings_.channels[c];
    return s.enabled && s.intensity_permille > 0 && !tripped_[c] && !forced_overtemp_;
}

// Averaged electrical power of a channel over [t0, t1), 0..1: intensity x
// strobe duty (capped by max duty in the strobe modes, as the device
// enforces it) x the fraction of the step its power line was high.
double LightModel::power(std::size_t c, MonotonicUs t0_us, MonotonicUs t1_us, const GpioWorld& gpio) const {
    if (!output_on(c) || t1_us <= t0_us) return 0.0;
    const pm::ChannelSettings& s = settings_.channels[c];
    const double window_us = static_cast<double>(t1_us - t0_us);
    const double max_duty = static_cast<double>(s.max_duty_permille) / pm::kPermilleMax;
    double duty = 1.0;
    switch (s.strobe_mode) {
        case StrobeMode::kContinuous: duty = 1.0; break;
        case StrobeMode::kGated:
            duty = std::min(max_duty, gpio.high_fraction(SimLine::kStrobe, t0_us, t1_us));
            break;
        case StrobeMode::kTriggeredPulse: {
            const MonotonicUs width_us = s.strobe_width_us;
            const MonotonicUs from_us = t0_us > width_us ? t0_us - width_us : 0;
            double lit_us = 0.0;
            MonotonicUs covered_to = t0_us;  // a retrigger inside a pulse does not add light
            for (const MonotonicUs edge : gpio.rising_edges(SimLine::kStrobe, from_us, t1_us)) {
                const MonotonicUs a = std::max({edge, t0_us, covered_to});
                const MonotonicUs b = std::min(edge + width_us, t1_us);
                if (b > a) lit_us += static_cast<double>(b - a);
                covered_to = std::max(covered_to, b);
            }
            duty = std::min(max_duty, lit_us / window_us);
            break;
        }
    }
    const double intensity = static_cast<double>(s.intensity_permille) / pm::kPermilleMax;
    return intensity * duty * gpio.high_fraction(power_line(c), t0_us, t1_us);
}

// Exact solution of the first-order model over one step with constant power,
// then the trip / release check at the step's end.
void LightModel::step(MonotonicUs t0_us, MonotonicUs t1_us, const GpioWorld& gpio) {
    const double dt_s = static_cast<double>(t1_us - t0_us) * 1e-6;
    const double decay = std::exp(-dt_s / thermal_.time_constant_s);
    for (std::size_t c = 0; c < pm::kLightChannelCount; ++c) {
        const double steady_c =
            thermal_.ambient_c + thermal_.full_power_rise_c * power(c, t0_us, t1_us, gpio);
        temperature_c_[c] = steady_c + (temperature_c_[c] - steady_c) * decay;
        if (!tripped_[c] && temperature_c_[c] >= thermal_.trip_c) {
            tripped_[c] = true;
            ++overtemp_trips_;
        } else if (tripped_[c] && temperature_c_[c] <= thermal_.clear_c) {
            tripped_[c] = false;
        }
    }
}

// docs/protocol-modbus.md §3: on expiry all enable coils are cleared and
// device fault bit 1 is set until the next feed. The timer re-arms, so a
// master that enables channels again without feeding loses them again one
// timeout later.
void LightModel::expire_watchdog(MonotonicUs at_us) {
    for (pm::ChannelSettings& ch : settings_.channels) ch.enabled = false;
    watchdog_expired_ = true;
    ++watchdog_expiries_;
    watchdog_deadline_us_ = at_us + static_cast<MonotonicUs>(settings_.watchdog_timeout_ms) * 1000U;
}

void LightModel::advance(MonotonicUs now_us, const GpioWorld& gpio, bool forced_overtemp) {
    if (now_us < now_us_) now_us = now_us_;
    for (;;) {
        const MonotonicUs step_end = stepped_to_us_ + step_us_;
        const bool wd_first = watchdog_deadline_us_ != 0 && watchdog_deadline_us_ <= step_end;
        const MonotonicUs next = wd_first ? watchdog_deadline_us_ : step_end;
        if (next > now_us) break;
        if (wd_first) {
            expire_watchdog(watchdog_deadline_us_);
        } else {
            step(stepped_to_us_, step_end, gpio);
            stepped_to_us_ = step_end;
        }
    }
    now_us_ = now_us;
    forced_overtemp_ = forced_overtemp;
}

std::uint8_t LightModel::write(pm::ModbusFunction function, std::uint16_t address,
                               std::span<const std::uint16_t> values, MonotonicUs now_us) {
    auto applied = pm::apply_write(map_, settings_, function, address, values);
    if (!applied) return static_cast<std::uint8_t>(pm::exception_for(applied.error()));
    const pm::ControllerSettings before = settings_;
    settings_ = *applied;
    if (now_us > now_us_) now_us_ = now_us;
    if (!is_register_write(function)) return 0;

    const MonotonicUs timeout_us = static_cast<MonotonicUs>(settings_.watchdog_timeout_ms) * 1000U;
    const bool timeout_written = covers(address, values.size(), map_.watchdog_timeout_ms);
    const bool fed =
        covers(address, values.size(), map_.watchdog_feed) && settings_.watchdog_feed != before.watchdog_feed;
    // Only a changing feed counter restarts the timer (a stuck master
    // repeating one value must not keep the lights alive); writing the
    // timeout (re)arms it from now, 0 switches it off.
    if (fed) watchdog_expired_ = false;
    if (fed || timeout_written) watchdog_deadline_us_ = timeout_us == 0 ? 0 : now_us_ + timeout_us;
    return 0;
}

std::uint8_t LightModel::check_read(pm::ModbusFunction function, std::uint16_t address,
                                    std::uint16_t count) const {
    auto checked = pm::check_read(map_, function, address, count);
    return checked ? 0 : static_cast<std::uint8_t>(pm::exception_for(checked.error()));
}

pm::ControllerStatus LightModel::status() const {
    pm::ControllerStatus st;
    st.device_id = pm::kEmaskLightDeviceId;
    st.firmware = firmware_;
    st.device_faults.watchdog_expired = watchdog_expired_;
    for (std::size_t c = 0; c < pm::kLightChannelCount; ++c) {
        const double t_0p1c = std::round(temperature_c_[c] * 10.0);
        st.channels[c].temperature_0p1c =
            static_cast<std::int16_t>(std::clamp(t_0p1c, static_cast<double>(pm::kTemperatureMin0p1c),
                                                 static_cast<double>(pm::kTemperatureMax0p1c)));
        st.channels[c].faults.over_temperature = tripped_[c] || forced_overtemp_;
    }
    return st;
}

LightChannelTruth LightModel::truth(LightChannel channel) const {
    const std::size_t c = index_of(channel);
    const pm::ChannelSettings& s = settings_.channels[c];
    LightChannelTruth t;
    t.enabled = s.enabled;
    t.output_on = output_on(c);
    t.intensity_permille = s.intensity_permille;
    t.strobe_mode = s.strobe_mode;
    t.strobe_width_us = s.strobe_width_us;
    t.max_duty_permille = s.max_duty_permille;
    t.temperature_c = temperature_c_[c];
    t.fault_bits = (tripped_[c] || forced_overtemp_) ? pm::channel_fault::kOverTemperature : 0;
    return t;
}

MonotonicUs LightModel::next_deadline_us() const noexcept {
    const MonotonicUs step_end = stepped_to_us_ + step_us_;
    if (watchdog_deadline_us_ != 0 && watchdog_deadline_us_ < step_end) return watchdog_deadline_us_;
    return step_end;
}

}  // namespace emask::sim
