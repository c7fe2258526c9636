#include "emask/sim/world.hpp"

#include <algorithm>

namespace emask::sim {

// ---- TurntableTruth ---------------------------------------------------------

void TurntableTruth::publish(const TurntableSample& sample) {
    std::lock_guard lock(mutex_);
    if (size_ > 0) {
        const TurntableSample& newest = ring_[(head_ + kCapacity - 1) % kCapacity];
        if (sample.t_us < newest.t_us) return;
    }
    ring_[head_] = sample;
    head_ = (head_ + 1) % kCapacity;
    size_ = std::min(size_ + 1, kCapacity);
}

TurntableSample TurntableTruth::latest() const {
    std::lock_guard lock(mutex_);
    if (size_ == 0) return {};
    return ring_[(head_ + kCapacity - 1) % kCapacity];
}

double TurntableTruth::angle_at_rad(MonotonicUs t_us) const {
    std::lock_guard lock(mutex_);
    if (size_ == 0) return 0.0;
    const std::size_t oldest = (head_ + kCapacity - size_) % kCapacity;
    auto at = [&](std::size_t i) -> const TurntableSample& { return ring_[(oldest + i) % kCapacity]; };
    const TurntableSample& first = at(0);
    const TurntableSample& last = at(size_ - 1);
    if (t_us <= first.t_us) return first.angle_rad;
    if (t_us >= last.t_us) {
        const double dt_s = static_cast<double>(t_us - last.t_us) * 1e-6;
        return last.angle_rad + last.velocity_rad_per_s * dt_s;
    }
    // Binary search for the last sample at or before t_us.
    std::size_t lo = 0;
    std::size_t hi = size_ - 1;  // at(lo).t <= t < at(hi).t
    while (hi - lo > 1) {
        const std::size_t mid = (lo + hi) / 2;
        if (at(mid).t_us <= t_us)
            lo = mid;
        else
            hi = mid;
    }
    const TurntableSample& a = at(lo);
    const TurntableSample& b = at(hi);
    if (b.t_us == a.t_us) return b.angle_rad;
    const double f = static_cast<double>(t_us - a.t_us) / static_cast<double>(b.t_us - a.t_us);
    return a.angle_rad + f * (b.angle_rad - a.angle_rad);
}

// ---- LightTruth -------------------------------------------------------------

void LightTruth::set(LightChannel channel, const LightChannelTruth& state) {
    std::lock_guard lock(mutex_);
    channels_[protocol::modbus::index_of(channel)] = state;
}

LightChannelTruth LightTruth::get(LightChannel channel) const {
    std::lock_guard lock(mutex_);
    return channels_[protocol::modbus::index_of(channel)];
}

// ---- GpioWorld --------------------------------------------------------------

const char* line_name(SimLine line) noexcept {
    switch (line) {
        case SimLine::kEstop: return "ESTOP";
        case SimLine::kStartButton: return "START_BUTTON";
        case SimLine::kStrobe: return "STROBE";
        case SimLine::kLightEnable: return "LIGHT_ENABLE";
        case SimLine::kProjectorEnable: return "PROJECTOR_ENABLE";
        case SimLine::kStatusLed: return "STATUS_LED";
    }
    return "UNKNOWN";
}

bool is_firmware_input(SimLine line) noexcept {
    return line == SimLine::kEstop || line == SimLine::kStartButton;
}

namespace {
std::size_t idx(SimLine line) { return static_cast<std::size_t>(line); }
}  // namespace

bool GpioWorld::level(SimLine line) const {
    std::lock_guard lock(mutex_);
    return level_[idx(line)];
}

void GpioWorld::set_level(SimLine line, bool level, MonotonicUs t_us) {
    std::vector<Listener> listeners;
    {
        std::lock_guard lock(mutex_);
        if (level_[idx(line)] == level) return;
        level_[idx(line)] = level;
        History& h = history_[idx(line)];
        if (h.size == kHistory) {
            // The oldest edge falls out: the level before the next-oldest is its level.
            h.initial_level = h.ring[(h.head + kHistory - h.size) % kHistory].level;
            --h.size;
        }
        h.ring[h.head] = LineEdge{t_us, level};
        h.head = (h.head + 1) % kHistory;
        ++h.size;
        listeners = listeners_;
    }
    for (const Listener& l : listeners) l(line, level, t_us);
}

bool GpioWorld::level_at(SimLine line, MonotonicUs t_us) const {
    std::lock_guard lock(mutex_);
    const History& h = history_[idx(line)];
    bool lvl = h.initial_level;
    const std::size_t oldest = (h.head + kHistory - h.size) % kHistory;
    for (std::size_t i = 0; i < h.size; ++i) {
        const LineEdge& e = h.ring[(oldest + i) % kHistory];
        if (e.t_us > t_us) break;
        lvl = e.level;
    }
    return lvl;
}

std::vector<MonotonicUs> GpioWorld::rising_edges(SimLine line, MonotonicUs t0_us, MonotonicUs t1_us) const {
    std::vector<MonotonicUs> out;
    std::lock_guard lock(mutex_);
    const History& h = history_[idx(line)];
    const std::size_t oldest = (h.head + kHistory - h.size) % kHistory;
    for (std::size_t i = 0; i < h.size; ++i) {
        const LineEdge& e = h.ring[(oldest + i) % kHistory];
        if (e.level && e.t_us >= t0_us && e.t_us < t1_us) out.push_back(e.t_us);
    }
    return out;
}

double GpioWorld::high_fraction(SimLine line, MonotonicUs t0_us, MonotonicUs t1_us) const {
    if (t1_us <= t0_us) return 0.0;
    std::lock_guard lock(mutex_);
    const History& h = history_[idx(line)];
    const std::size_t oldest = (h.head + kHistory - h.size) % kHistory;
    bool lvl = h.initial_level;
    MonotonicUs since = t0_us;
    MonotonicUs high_us = 0;
    for (std::size_t i = 0; i < h.size; ++i) {
        const LineEdge& e = h.ring[(oldest + i) % kHistory];
        if (e.t_us <= t0_us) {
            lvl = e.level;
            continue;
        }
        if (e.t_us >= t1_us) break;
        if (lvl) high_us += e.t_us - since;
        since = e.t_us;
        lvl = e.level;
    }
    if (lvl) high_us += t1_us - since;
    return static_cast<double>(high_us) / static_cast<double>(t1_us - t0_us);
}

void GpioWorld::add_listener(Listener listener) {
    std::lock_guard lock(mutex_);
    listeners_.push_back(std::move(listener));
}

// ---- World ------------------------------------------------------------------

std::uint64_t World::derive_seed(std::string_view component) const noexcept {
    // FNV-1a of the name, mixed with the run seed by splitmix64.
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (const char c : component) {
        h ^= static_cast<std::uint8_t>(c);
        h *= 0x100000001b3ULL;
    }
    std::uint64_t z = seed_ ^ h;
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

void World::run_timers(MonotonicUs now_us) {
    MonotonicUs due = faults.button_release_at_us.load();
    if (due != 0 && now_us >= due && faults.button_release_at_us.compare_exchange_strong(due, 0))
        gpio.set_level(SimLine::kStartButton, false, now_us);
}

double World::light_exposure(LightChannel channel, MonotonicUs t0_us, MonotonicUs t1_us) const {
    if (t1_us <= t0_us) return 0.0;
    const LightChannelTruth ch = light.get(channel);
    if (!ch.output_on || ch.intensity_permille == 0) return 0.0;
    const SimLine power = channel == LightChannel::kLine ? SimLine::kProjectorEnable : SimLine::kLightEnable;
    const MonotonicUs mid_us = t0_us + (t1_us - t0_us) / 2;
    if (!gpio.level_at(power, mid_us)) return 0.0;
    const double intensity = static_cast<double>(ch.intensity_permille) / 1000.0;
    const double window_us = static_cast<double>(t1_us - t0_us);
    switch (ch.strobe_mode) {
        case StrobeMode::kContinuous: return intensity;
        case StrobeMode::kGated: return intensity * gpio.high_fraction(SimLine::kStrobe, t0_us, t1_us);
        case StrobeMode::kTriggeredPulse: {
            const MonotonicUs width_us = ch.strobe_width_us;
            const MonotonicUs from_us = t0_us > width_us ? t0_us - width_us : 0;
            double lit_us = 0.0;
            MonotonicUs covered_to = t0_us;  // pulses do not add up where they overlap (retrigger)
            for (const MonotonicUs edge : gpio.rising_edges(SimLine::kStrobe, from_us, t1_us)) {
                const MonotonicUs a = std::max({edge, t0_us, covered_to});
                const MonotonicUs b = std::min(edge + width_us, t1_us);
                if (b > a) lit_us += static_cast<double>(b - a);
                covered_to = std::max(covered_to, b);
            }
            return intensity * std::min(1.0, lit_us / window_us);
        }
    }
    return 0.0;
}

}  // namespace emask::sim
