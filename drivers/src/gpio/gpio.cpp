// The role layer of Gpio (backend-independent): config checks, requests,
// one epoll descriptor over all event lines, debounce and loss accounting.
#include "emask/drivers/gpio.hpp"

#include <sys/epoll.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <string>
#include <utility>

#include "gpio/edge_filter.hpp"

namespace emask::drivers {

const char* to_string(GpioRole role) noexcept {
    switch (role) {
        case GpioRole::kLightEnable: return "light_enable";
        case GpioRole::kStrobe: return "strobe";
        case GpioRole::kProjectorEnable: return "projector_enable";
        case GpioRole::kStatusLed: return "status_led";
        case GpioRole::kEstop: return "estop";
        case GpioRole::kStartButton: return "start_button";
    }
    return "unknown";
}

std::optional<GpioRole> gpio_role_from_string(std::string_view name) noexcept {
    for (GpioRole r : kAllGpioRoles) {
        if (name == to_string(r)) return r;
    }
    return std::nullopt;
}

bool is_output_role(GpioRole role) noexcept {
    return role != GpioRole::kEstop && role != GpioRole::kStartButton;
}

bool is_mandatory_role(GpioRole role) noexcept {
    return role == GpioRole::kEstop || role == GpioRole::kLightEnable;
}

const char* to_string(GpioBias bias) noexcept {
    switch (bias) {
        case GpioBias::kAsIs: return "as-is";
        case GpioBias::kDisabled: return "disabled";
        case GpioBias::kPullUp: return "pull-up";
        case GpioBias::kPullDown: return "pull-down";
    }
    return "unknown";
}

std::optional<GpioBias> gpio_bias_from_string(std::string_view name) noexcept {
    for (GpioBias b : {GpioBias::kAsIs, GpioBias::kDisabled, GpioBias::kPullUp, GpioBias::kPullDown}) {
        if (name == to_string(b)) return b;
    }
    return std::nullopt;
}

const char* to_string(GpioEdge edge) noexcept { return edge == GpioEdge::kRising ? "rising" : "falling"; }

std::string GpioLineRef::text() const { return offset ? std::to_string(*offset) : name; }

Expected<GpioLineRef> parse_gpio_line(std::string_view text, std::string_view what) {
    const auto invalid = [&](const std::string& why) {
        return Status(StatusCode::kInvalidArgument,
                      std::string(what) + " = \"" + std::string(text) + "\": " + why);
    };
    if (text.empty()) return invalid("no line (give a name as gpioinfo shows it, or an offset)");
    GpioLineRef ref;
    if (std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        std::uint32_t v = 0;
        const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (ec != std::errc() || ptr != text.data() + text.size() || v > 65535)
            return invalid("line offset out of range [0, 65535]");
        ref.offset = v;
        return ref;
    }
    ref.name = std::string(text);
    return ref;
}

namespace {

bool same_line(const GpioLineRef& a, const GpioLineRef& b) {
    if (a.offset && b.offset) return *a.offset == *b.offset;
    return !a.offset && !b.offset && !a.name.empty() && a.name == b.name;
}

std::string role_key(std::string_view config_key, GpioRole role) {
    return (config_key.empty() ? std::string("gpio") : std::string(config_key)) + "." + to_string(role);
}

Status invalid(const std::string& key, const std::string& why) {
    return Status(StatusCode::kInvalidArgument, key + ": " + why);
}

}  // namespace

Status validate_gpio_config(const GpioConfig& config, std::string_view config_key) {
    if (config.consumer.empty())
        return invalid((config_key.empty() ? std::string("gpio") : std::string(config_key)) + ".consumer",
                       "empty consumer name");
    for (GpioRole role : kAllGpioRoles) {
        const GpioLineConfig* line = config.find(role);
        const std::string key = role_key(config_key, role);
        if (line == nullptr) {
            if (is_mandatory_role(role))
                return invalid(key, role == GpioRole::kEstop
                                        ? "missing: the e-stop input is mandatory"
                                        : "missing: the light power enable is mandatory");
            continue;
        }
        if (line->line.name.empty() && !line->line.offset) return invalid(key, "no line given");
        const bool output = is_output_role(role);
        if (line->direction && (*line->direction == GpioDirection::kOutput) != output)
            return invalid(key, std::string("configured as ") + (output ? "input" : "output") + ", but " +
                                    to_string(role) + " is an " + (output ? "output" : "input") + " role");
        if (!output && line->initial_active)
            return invalid(
                key, "an initial value is given, but " + std::string(to_string(role)) + " is an input role");
        if (output && line->debounce_us != 0)
            return invalid(
                key, "debounce_us is given, but " + std::string(to_string(role)) + " is an output role");
        for (GpioRole other : kAllGpioRoles) {
            if (other == role) break;
            const GpioLineConfig* o = config.find(other);
            if (o != nullptr && same_line(o->line, line->line))
                return invalid(key, "line " + line->line.text() + " is also " + role_key(config_key, other));
        }
    }
    return Status::ok();
}

struct Gpio::Role {
    GpioRole role;
    std::unique_ptr<GpioLine> line;
    gpio_internal::EdgeFilter filter;
    bool events = false;
};

Gpio::Gpio(std::unique_ptr<GpioChip> chip, std::string config_key)
    : chip_(std::move(chip)), config_key_(std::move(config_key)) {}

Gpio::~Gpio() = default;

Expected<std::unique_ptr<Gpio>> Gpio::create(std::unique_ptr<GpioChip> chip, const GpioConfig& config,
                                             std::string_view config_key) {
    if (Status s = validate_gpio_config(config, config_key); !s) return s;
    if (!chip) return Status(StatusCode::kInvalidArgument, "gpio: no chip");
    std::unique_ptr<Gpio> gpio(new Gpio(std::move(chip), std::string(config_key)));
    gpio->epoll_ = UniqueFd(::epoll_create1(EPOLL_CLOEXEC));
    if (!gpio->epoll_) return Status::from_errno(errno, "gpio: epoll_create1");

    // Resolve every line first: two roles on one offset (one by name, one by
    // number) would otherwise surface as an unhelpful "busy".
    std::array<std::optional<std::uint32_t>, kGpioRoleCount> offsets{};
    for (GpioRole role : kAllGpioRoles) {
        const GpioLineConfig* line = config.find(role);
        if (line == nullptr) continue;
        const std::string key = role_key(config_key, role);
        auto offset = gpio->chip_->find_line(line->line);
        if (!offset) return Status(offset.status()).prefix(key);
        for (GpioRole other : kAllGpioRoles) {
            const auto& o = offsets[static_cast<std::size_t>(other)];
            if (o && *o == *offset)
                return invalid(key, "line " + line->line.text() + " is offset " + std::to_string(*offset) +
                                        ", already used by " + role_key(config_key, other));
        }
        offsets[static_cast<std::size_t>(role)] = *offset;
    }

    for (GpioRole role : kAllGpioRoles) {
        const GpioLineConfig* line = config.find(role);
        if (line == nullptr) continue;
        const std::string key = role_key(config_key, role);
        GpioLineRequest req;
        req.line.offset = offsets[static_cast<std::size_t>(role)];
        req.consumer = config.consumer;
        req.direction = is_output_role(role) ? GpioDirection::kOutput : GpioDirection::kInput;
        req.edge_events = !is_output_role(role);
        req.active_low = line->active_low;
        req.bias = line->bias;
        req.initial_active = line->initial_active.value_or(false);
        auto requested = gpio->chip_->request_line(req);
        if (!requested) return Status(requested.status()).prefix(key);
        auto r = std::make_unique<Role>(
            Role{role, std::move(*requested), gpio_internal::EdgeFilter(line->debounce_us)});
        if (req.edge_events) {
            r->events = true;
            auto level = r->line->get();
            if (!level) return Status(level.status()).prefix(key);
            r->filter.seed(*level);
            epoll_event ev{};
            ev.events = EPOLLIN;
            ev.data.u32 = static_cast<std::uint32_t>(role);
            if (::epoll_ctl(gpio->epoll_.get(), EPOLL_CTL_ADD, r->line->event_fd(), &ev) < 0)
                return Status::from_errno(errno, key + ": epoll_ctl");
        }
        gpio->roles_[static_cast<std::size_t>(role)] = std::move(r);
    }
    return gpio;
}

bool Gpio::has(GpioRole role) const noexcept { return roles_[static_cast<std::size_t>(role)] != nullptr; }

Status Gpio::set(GpioRole role, bool active) {
    const auto& r = roles_[static_cast<std::size_t>(role)];
    const std::string key = role_key(config_key_, role);
    if (!r) return invalid(key, "not configured");
    if (!is_output_role(role)) return invalid(key, "is an input role");
    Status s = r->line->set(active);
    return s ? s : s.prefix(key);
}

Expected<bool> Gpio::get(GpioRole role) {
    const auto& r = roles_[static_cast<std::size_t>(role)];
    const std::string key = role_key(config_key_, role);
    if (!r) return invalid(key, "not configured");
    auto v = r->line->get();
    if (!v) return Status(v.status()).prefix(key);
    return v;
}

std::optional<MonotonicUs> Gpio::next_deadline_us() const noexcept {
    std::optional<MonotonicUs> best;
    for (const auto& r : roles_) {
        if (!r || !r->events) continue;
        if (const auto d = r->filter.deadline(); d && (!best || *d < *best)) best = d;
    }
    return best;
}

void Gpio::push(const GpioEvent& event) noexcept {
    if (queue_size_ == kQueueCapacity) {
        ++stats_.queue_overflows;  // keep the newest: drop the oldest
        queue_head_ = (queue_head_ + 1) % kQueueCapacity;
        --queue_size_;
    }
    queue_[(queue_head_ + queue_size_) % kQueueCapacity] = event;
    ++queue_size_;
}

GpioEvent Gpio::pop() noexcept {
    const GpioEvent e = queue_[queue_head_];
    queue_head_ = (queue_head_ + 1) % kQueueCapacity;
    --queue_size_;
    ++stats_.events;
    return e;
}

Status Gpio::collect(MonotonicUs now_us) {
    constexpr std::size_t kBatch = 16;  // the uAPI v1 kernel FIFO size
    std::array<GpioLineEvent, kBatch> batch{};
    for (const auto& r : roles_) {
        if (!r || !r->events) continue;
        for (;;) {
            auto n = r->line->read_events(batch);
            if (!n) return Status(n.status()).prefix(role_key(config_key_, r->role));
            for (std::size_t i = 0; i < *n; ++i) {
                const auto d = r->filter.on_edge(batch[i].edge, batch[i].timestamp_us);
                if (d.deliver) push(GpioEvent{r->role, batch[i].edge, batch[i].timestamp_us, d.after_loss});
            }
            if (*n < kBatch) break;
            ++stats_.full_reads;
        }
        if (const auto due = r->filter.deadline(); due && now_us >= *due) {
            auto level = r->line->get();
            if (!level) return Status(level.status()).prefix(role_key(config_key_, r->role));
            if (const auto e = r->filter.settle(now_us, *level))
                push(GpioEvent{r->role, e->edge, e->timestamp_us, false});
        }
    }
    stats_.debounced = 0;
    stats_.suspected_lost = 0;
    for (const auto& r : roles_) {
        if (!r) continue;
        stats_.debounced += r->filter.debounced();
        stats_.suspected_lost += r->filter.suspected_lost();
    }
    return Status::ok();
}

Expected<GpioEvent> Gpio::wait_event(std::chrono::milliseconds timeout) {
    const MonotonicUs deadline_us =
        monotonic_now_us() + static_cast<MonotonicUs>(std::max<std::int64_t>(timeout.count(), 0)) * 1000U;
    for (;;) {
        if (queue_size_ != 0) return pop();
        const MonotonicUs now = monotonic_now_us();
        if (Status s = collect(now); !s) return s;
        if (queue_size_ != 0) return pop();
        if (now >= deadline_us)
            return Status(StatusCode::kTimeout, (config_key_.empty() ? std::string("gpio") : config_key_) +
                                                    ": no edge within " + std::to_string(timeout.count()) +
                                                    " ms");
        MonotonicUs wake = deadline_us;
        if (const auto settle = next_deadline_us(); settle && *settle < wake) wake = std::max(*settle, now);
        const int wait_ms = static_cast<int>((wake - now + 999U) / 1000U);
        epoll_event ev[4];
        if (::epoll_wait(epoll_.get(), ev, 4, wait_ms) < 0 && errno != EINTR)
            return Status::from_errno(errno, "gpio: epoll_wait");
    }
}

Expected<std::size_t> Gpio::poll_events(std::span<GpioEvent> out) {
    if (Status s = collect(monotonic_now_us()); !s) return s;
    std::size_t n = 0;
    while (n < out.size() && queue_size_ != 0) out[n++] = pop();
    return n;
}

}  // namespace emask::drivers
