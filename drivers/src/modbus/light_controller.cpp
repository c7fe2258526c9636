#include "emask/drivers/light_controller.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "emask/protocol/modbus/values.hpp"

namespace emask::drivers {

namespace pm = protocol::modbus;

namespace {

constexpr std::uint32_t kMaxTimeoutMs = 60'000;
constexpr std::uint32_t kMaxAttempts = 10;

// Worth another try: the request may well succeed a moment later.
bool retryable(const ModbusError& e) noexcept {
    switch (e.kind) {
        case ModbusErrorKind::kTimeout:
        case ModbusErrorKind::kBadCrc:
        case ModbusErrorKind::kBadReply:
        case ModbusErrorKind::kDisconnected:
        case ModbusErrorKind::kIo: return true;
        case ModbusErrorKind::kException: return e.exception_code == 6;  // server device busy
        default: return false;
    }
}

// The controller did not (intelligibly) answer. An exception response is an
// answer: communication works, the request was wrong.
bool is_comms_failure(const ModbusError& e) noexcept {
    switch (e.kind) {
        case ModbusErrorKind::kTimeout:
        case ModbusErrorKind::kBadCrc:
        case ModbusErrorKind::kBadReply:
        case ModbusErrorKind::kDisconnected:
        case ModbusErrorKind::kIo: return true;
        default: return false;
    }
}

std::string describe(const protocol::DecodeError& e) {
    return std::string(e.field) + " (address " + std::to_string(e.offset) +
           "): " + protocol::to_string(e.code);
}

Status invalid_option(const std::string& why) {
    return Status(StatusCode::kInvalidArgument, "light controller options: " + why);
}

Status check_options(const LightControllerOptions& o) {
    if (o.timeout_ms < 1 || o.timeout_ms > kMaxTimeoutMs)
        return invalid_option("timeout_ms " + std::to_string(o.timeout_ms) + " outside 1..60000");
    if (o.attempts < 1 || o.attempts > kMaxAttempts)
        return invalid_option("attempts " + std::to_string(o.attempts) + " outside 1..10");
    if (o.backoff_initial_ms > o.backoff_max_ms || o.backoff_max_ms > kMaxTimeoutMs)
        return invalid_option("back-off " + std::to_string(o.backoff_initial_ms) + ".." +
                              std::to_string(o.backoff_max_ms) + " ms (need initial <= max <= 60000)");
    if (o.fault_after_failures < 1) return invalid_option("fault_after_failures must be at least 1");
    if (!pm::check_watchdog_timeout_ms(o.watchdog_timeout_ms, "watchdog_timeout_ms"))
        return invalid_option("watchdog_timeout_ms " + std::to_string(o.watchdog_timeout_ms) +
                              " must be 0 (off) or 10..60000");
    if (o.watchdog_timeout_ms != 0 && o.watchdog_feed_period_ms >= o.watchdog_timeout_ms)
        return invalid_option("watchdog_feed_period_ms " + std::to_string(o.watchdog_feed_period_ms) +
                              " must be shorter than watchdog_timeout_ms " +
                              std::to_string(o.watchdog_timeout_ms));
    return Status::ok();
}

void sleep_ms(std::uint32_t ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

}  // namespace

bool LightStatus::any_fault_bit() const noexcept {
    if (controller.device_faults.any()) return true;
    return std::any_of(controller.channels.begin(), controller.channels.end(),
                       [](const pm::ChannelStatus& c) { return c.faults.any(); });
}

// A read plan with the buffers its replies land in, sized once at start.
struct LightController::ReadBuffers {
    pm::ReadPlan plan;
    std::vector<std::uint16_t> words;  // every read's values, back to back
    std::vector<pm::RegisterBlock> blocks;

    void size_for(const pm::ReadPlan& p) {
        plan = p;
        std::size_t total = 0;
        for (const pm::ModbusRead& r : plan.view()) total += r.count;
        words.assign(total, 0);
        blocks.resize(plan.count);
    }
};

struct LightController::Plans {
    ReadBuffers settings;
    ReadBuffers status;
    std::unique_ptr<bool[]> coils;  // FC 1 replies, before widening to words
    std::size_t coil_capacity = 0;
};

LightController::LightController(std::unique_ptr<ModbusLink> link, const LightControllerOptions& options,
                                 const pm::RegisterMap& map, std::uint32_t feed_period_ms)
    : link_(std::move(link)),
      options_(options),
      map_(map),
      feed_period_ms_(feed_period_ms),
      plans_(std::make_unique<Plans>()) {}

LightController::~LightController() = default;

Expected<std::unique_ptr<LightController>> LightController::start(std::unique_ptr<ModbusLink> link,
                                                                  const LightControllerOptions& options,
                                                                  const pm::RegisterMap& map) {
    if (!link) return Status(StatusCode::kInvalidArgument, "light controller: no Modbus link");
    if (Status st = check_options(options); !st) return st;
    auto valid = pm::validate(map);
    if (!valid) {
        return Status(StatusCode::kInvalidArgument,
                      "light controller register map: " + describe(valid.error()));
    }
    auto settings_plan = pm::plan_settings_read(map);
    auto status_plan = pm::plan_status_read(map);
    if (!settings_plan || !status_plan) {
        return Status(StatusCode::kInvalidArgument,
                      "light controller register map: " +
                          describe(!settings_plan ? settings_plan.error() : status_plan.error()));
    }
    std::uint32_t period = options.watchdog_feed_period_ms;
    if (period == 0) period = std::max<std::uint32_t>(1, options.watchdog_timeout_ms / 3);

    std::unique_ptr<LightController> lc(new LightController(std::move(link), options, map, period));
    lc->plans_->settings.size_for(*settings_plan);
    lc->plans_->status.size_for(*status_plan);
    for (const pm::ReadPlan* p : {&*settings_plan, &*status_plan}) {
        for (const pm::ModbusRead& r : p->view()) {
            if (r.function == pm::ModbusFunction::kReadCoils)
                lc->plans_->coil_capacity = std::max<std::size_t>(lc->plans_->coil_capacity, r.count);
        }
    }
    lc->plans_->coils = std::make_unique<bool[]>(std::max<std::size_t>(1, lc->plans_->coil_capacity));

    if (Status st = lc->bring_up(); !st) return st;
    return lc;
}

// ---------------------------------------------------------------- requests

template <typename Call>
Status LightController::with_retries(Call&& call) {
    std::uint32_t backoff_ms = options_.backoff_initial_ms;
    for (std::uint32_t attempt = 1;; ++attempt) {
        Status st = call();
        if (st || attempt >= options_.attempts || !retryable(link_->last_error())) return st;
        ++retries_;
        sleep_ms(backoff_ms);
        backoff_ms = std::min(backoff_ms * 2U, options_.backoff_max_ms);
    }
}

Status LightController::write_one(const pm::ModbusWrite& w) {
    const std::uint32_t t = options_.timeout_ms;
    return with_retries([&]() -> Status {
        switch (w.function) {
            case pm::ModbusFunction::kWriteSingleCoil:
                return link_->write_coil(w.address, w.values[0] != 0, t);
            case pm::ModbusFunction::kWriteMultipleCoils: {
                std::array<bool, pm::kMaxPlanValues> bits{};
                for (std::size_t i = 0; i < w.count; ++i) bits[i] = w.values[i] != 0;
                return link_->write_coils(w.address, std::span<const bool>(bits.data(), w.count), t);
            }
            case pm::ModbusFunction::kWriteSingleRegister:
                return link_->write_register(w.address, w.values[0], t);
            case pm::ModbusFunction::kWriteMultipleRegisters:
                return link_->write_registers(w.address, w.view(), t);
            default: break;
        }
        return Status(StatusCode::kUnsupported, "light controller: unexpected write function");
    });
}

Status LightController::apply(const pm::WritePlan& plan) {
    for (const pm::ModbusWrite& w : plan.view()) {
        if (Status st = write_one(w); !st) return st;
    }
    return Status::ok();
}

Status LightController::read_plan(ReadBuffers& buffers) {
    const std::uint32_t t = options_.timeout_ms;
    std::size_t offset = 0;
    for (std::size_t i = 0; i < buffers.plan.count; ++i) {
        const pm::ModbusRead& r = buffers.plan.reads[i];
        const std::span<std::uint16_t> out(buffers.words.data() + offset, r.count);
        Status st = with_retries([&]() -> Status {
            switch (r.function) {
                case pm::ModbusFunction::kReadCoils: {
                    const std::span<bool> bits(plans_->coils.get(), r.count);
                    Status s = link_->read_coils(r.address, bits, t);
                    if (s)
                        std::transform(bits.begin(), bits.end(), out.begin(),
                                       [](bool b) { return b ? 1 : 0; });
                    return s;
                }
                case pm::ModbusFunction::kReadHoldingRegisters:
                    return link_->read_holding_registers(r.address, out, t);
                case pm::ModbusFunction::kReadInputRegisters:
                    return link_->read_input_registers(r.address, out, t);
                default: break;
            }
            return Status(StatusCode::kUnsupported, "light controller: unexpected read function");
        });
        if (!st) return st;
        const pm::ModbusTable table = r.function == pm::ModbusFunction::kReadCoils ? pm::ModbusTable::kCoil
                                      : r.function == pm::ModbusFunction::kReadInputRegisters
                                          ? pm::ModbusTable::kInputRegister
                                          : pm::ModbusTable::kHoldingRegister;
        buffers.blocks[i] = pm::RegisterBlock{table, r.address, out};
        offset += r.count;
    }
    return Status::ok();
}

Status LightController::read_settings(pm::ControllerSettings& out) {
    if (Status st = read_plan(plans_->settings); !st) return st;
    auto decoded = pm::decode_settings(map_, plans_->settings.blocks);
    if (!decoded) {
        return Status(StatusCode::kProtocol,
                      "light controller on " + link_->config().url +
                          " reports a setting out of range: " + describe(decoded.error()));
    }
    out = *decoded;
    return Status::ok();
}

Status LightController::read_controller_status(pm::ControllerStatus& out) {
    if (Status st = read_plan(plans_->status); !st) return st;
    auto decoded = pm::decode_status(map_, plans_->status.blocks);
    if (!decoded) {
        return Status(
            StatusCode::kProtocol,
            "light controller on " + link_->config().url +
                " reports a value out of range (sensor missing or broken?): " + describe(decoded.error()));
    }
    out = *decoded;
    return Status::ok();
}

// Counts an operation's outcome towards the fault latch.
Status LightController::record(Status result) {
    if (result) {
        consecutive_failures_ = 0;
        return result;
    }
    ++failed_operations_;
    if (!is_comms_failure(link_->last_error())) {
        consecutive_failures_ = 0;  // the controller answered
        return result;
    }
    ++consecutive_failures_;
    if (!fault_ && consecutive_failures_ >= options_.fault_after_failures) {
        fault_ = LightFault{
            std::to_string(consecutive_failures_) + " consecutive failures, last: " + result.message(),
            result.code(), monotonic_now_us(), consecutive_failures_};
    } else if (fault_) {
        fault_->consecutive_failures = consecutive_failures_;
    }
    return result;
}

// --------------------------------------------------------------- bring-up

Status LightController::bring_up() {
    const std::string on = "light controller on " + link_->config().url;
    if (options_.check_device_id) {
        std::array<std::uint16_t, 1> id{};
        Status st = record(with_retries([&] {
            return link_->read_input_registers(static_cast<std::uint16_t>(map_.device_id), id,
                                               options_.timeout_ms);
        }));
        if (!st) return st;
        if (id[0] != pm::kEmaskLightDeviceId) {
            char hex[8];
            std::snprintf(hex, sizeof hex, "0x%04X", static_cast<unsigned>(id[0]));
            return Status(StatusCode::kProtocol, on + ": device id " + hex + " at input register " +
                                                     std::to_string(map_.device_id) +
                                                     " is not an emask light controller (0x4C43)");
        }
    }
    // Settings first: the feed register's current value is where the counter
    // continues, since only a change of it restarts the controller's timer.
    pm::ControllerSettings settings;
    if (Status st = record(read_settings(settings)); !st) return st;
    commanded_ = settings;
    commanded_valid_ = true;
    if (options_.manage_watchdog) {
        if (Status st = configure_watchdog(settings.watchdog_feed, monotonic_now_us()); !st) return st;
    }
    seen_reconnects_ = link_->counters().reconnects;
    reconfigure_pending_ = false;
    return Status::ok();
}

Status LightController::configure_watchdog(std::uint16_t current_feed, MonotonicUs now_us) {
    auto plan = pm::plan_watchdog_timeout(map_, static_cast<std::uint16_t>(options_.watchdog_timeout_ms));
    if (!plan) {
        return Status(StatusCode::kInvalidArgument,
                      "light controller on " + link_->config().url + ": " + describe(plan.error()));
    }
    if (Status st = record(apply(*plan)); !st) return st;
    commanded_.watchdog_timeout_ms = static_cast<std::uint16_t>(options_.watchdog_timeout_ms);
    feed_counter_ = current_feed;
    if (options_.watchdog_timeout_ms == 0) return Status::ok();
    return record(feed(now_us));
}

Status LightController::feed(MonotonicUs now_us) {
    auto plan = pm::plan_watchdog_feed(map_, ++feed_counter_);
    if (!plan) return Status(StatusCode::kInvalidArgument, "light controller: " + describe(plan.error()));
    Status st = apply(*plan);
    if (st) {
        // On a fixed grid, so the period does not drift by the I/O loop's
        // lateness; a feed that is early (start, reconfigure) or more than a
        // period late starts a new grid.
        const MonotonicUs period_us = static_cast<MonotonicUs>(feed_period_ms_) * 1000U;
        if (now_us >= next_feed_us_ && now_us - next_feed_us_ < period_us) {
            next_feed_us_ += period_us;
        } else {
            next_feed_us_ = now_us + period_us;
        }
        ++watchdog_feeds_;
    }
    return st;
}

Status LightController::reset_fault() {
    Status st = bring_up();
    if (st) {
        fault_.reset();
        consecutive_failures_ = 0;
    } else if (fault_) {
        fault_->reason = "reset failed: " + st.message();
        fault_->code = st.code();
    }
    return st;
}

// ------------------------------------------------------------- operations

Status LightController::guard_writes() const {
    if (!fault_) return Status::ok();
    return Status(StatusCode::kBadState, "light controller on " + link_->config().url + ": fault latched (" +
                                             fault_->reason + "); call reset_fault() once it answers again");
}

Status LightController::refresh_commanded() {
    if (commanded_valid_) return Status::ok();
    pm::ControllerSettings settings;
    Status st = record(read_settings(settings));
    if (st) {
        commanded_ = settings;
        commanded_valid_ = true;
    }
    return st;
}

Status LightController::set_channel(LightChannel channel, const pm::ChannelSettings& settings) {
    if (Status st = guard_writes(); !st) return st;
    auto plan = pm::plan_channel_write(map_, channel, settings);
    if (!plan) {
        return Status(StatusCode::kInvalidArgument, std::string("light ") + pm::to_string(channel) +
                                                        ": value out of range: " + describe(plan.error()));
    }
    Status st = record(apply(*plan));
    if (st) {
        commanded_.channel(channel) = settings;
    } else {
        commanded_valid_ = false;  // partly written: read back before the next partial change
    }
    return st;
}

template <typename Change>
Status LightController::update_channel(LightChannel channel, Change&& change) {
    if (Status st = guard_writes(); !st) return st;
    if (Status st = refresh_commanded(); !st) return st;
    pm::ChannelSettings settings = commanded_.channel(channel);
    change(settings);
    return set_channel(channel, settings);
}

Status LightController::set_enabled(LightChannel channel, bool enabled) {
    return update_channel(channel, [&](pm::ChannelSettings& s) { s.enabled = enabled; });
}

Status LightController::set_intensity(LightChannel channel, std::uint32_t intensity_permille) {
    if (!pm::check_permille(intensity_permille, "intensity_permille")) {
        return Status(StatusCode::kInvalidArgument, std::string("light ") + pm::to_string(channel) +
                                                        ": intensity " + std::to_string(intensity_permille) +
                                                        " permille is outside 0..1000");
    }
    return update_channel(channel, [&](pm::ChannelSettings& s) {
        s.intensity_permille = static_cast<std::uint16_t>(intensity_permille);
    });
}

Status LightController::set_strobe(LightChannel channel, pm::StrobeMode mode, std::uint32_t width_us) {
    if (!pm::check_strobe_width_us(width_us, "strobe_width_us")) {
        return Status(StatusCode::kInvalidArgument, std::string("light ") + pm::to_string(channel) +
                                                        ": strobe width " + std::to_string(width_us) +
                                                        " us is outside 1..1000000");
    }
    if (!pm::decode_strobe_mode(static_cast<std::uint16_t>(mode), "strobe_mode")) {
        return Status(StatusCode::kInvalidArgument, std::string("light ") + pm::to_string(channel) +
                                                        ": unknown strobe mode " +
                                                        std::to_string(static_cast<unsigned>(mode)));
    }
    return update_channel(channel, [&](pm::ChannelSettings& s) {
        s.strobe_mode = mode;
        s.strobe_width_us = width_us;
    });
}

Status LightController::all_off() {
    if (Status st = guard_writes(); !st) return st;
    auto plan = pm::plan_all_off(map_);
    if (!plan) return Status(StatusCode::kInvalidArgument, "light controller: " + describe(plan.error()));
    Status st = record(apply(*plan));
    if (st) {
        for (pm::ChannelSettings& c : commanded_.channels) c.enabled = false;
    } else {
        commanded_valid_ = false;
    }
    return st;
}

Expected<LightStatus> LightController::status() {
    LightStatus out;
    if (Status st = record(read_settings(out.settings)); !st) return st;
    if (Status st = record(read_controller_status(out.controller)); !st) return st;
    commanded_ = out.settings;
    commanded_valid_ = true;
    out.comms = counters();
    out.fault = fault_;
    return out;
}

Status LightController::service(MonotonicUs now_us) {
    if (link_->counters().reconnects != seen_reconnects_) {
        // The controller (or its gateway) may have rebooted with defaults:
        // configure its watchdog again and read settings before changing them.
        seen_reconnects_ = link_->counters().reconnects;
        reconfigure_pending_ = true;
        commanded_valid_ = false;
    }
    if (!options_.manage_watchdog) return Status::ok();
    if (fault_) {
        return Status(StatusCode::kBadState, "light controller on " + link_->config().url +
                                                 ": fault latched, not feeding the watchdog (" +
                                                 fault_->reason + ")");
    }
    if (reconfigure_pending_) {
        pm::ControllerSettings settings;
        if (Status st = record(read_settings(settings)); !st) return st;
        commanded_ = settings;
        commanded_valid_ = true;
        if (Status st = configure_watchdog(settings.watchdog_feed, now_us); !st) return st;
        reconfigure_pending_ = false;
        return Status::ok();
    }
    if (options_.watchdog_timeout_ms == 0) return Status::ok();
    if (now_us < next_feed_us_) return Status::ok();
    return record(feed(now_us));
}

LightCommsCounters LightController::counters() const noexcept {
    const ModbusLinkCounters& l = link_->counters();
    LightCommsCounters c;
    c.requests = l.requests;
    c.retries = retries_;
    c.timeouts = l.timeouts;
    c.crc_errors = l.crc_errors;
    c.bad_replies = l.bad_replies;
    c.exceptions = l.exceptions;
    c.disconnects = l.disconnects;
    c.reconnects = l.reconnects;
    c.failed_operations = failed_operations_;
    c.watchdog_feeds = watchdog_feeds_;
    return c;
}

}  // namespace emask::drivers
