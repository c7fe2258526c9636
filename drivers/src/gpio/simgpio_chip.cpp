#include "gpio/simgpio_chip.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "emask/drivers/sim_socket.hpp"
#include "emask/protocol/sim/gpio_wire.hpp"

namespace emask::drivers::gpio_internal {
namespace {

namespace ps = emask::protocol::sim;

// How long a request may wait for the simulator's reply. Generous: the
// simulator answers in microseconds; this only bounds a hung simulator.
constexpr int kReplyTimeoutMs = 1000;
// The line destructor waits this long for the release to be confirmed, so a
// line released and requested again at once is never reported busy.
constexpr int kReleaseTimeoutMs = 200;
// A real chip has at most a few hundred lines; this bounds the name table.
constexpr std::uint32_t kMaxLines = 1024;

using Record = std::array<std::uint8_t, ps::kGpioMaxRecordBytes>;

template <std::size_t N>
std::span<const std::uint8_t> span_of(const std::array<std::uint8_t, N>& a) {
    return {a.data(), a.size()};
}

ps::GpioWireBias wire_bias(GpioBias bias) noexcept {
    switch (bias) {
        case GpioBias::kAsIs: return ps::GpioWireBias::kAsIs;
        case GpioBias::kDisabled: return ps::GpioWireBias::kDisabled;
        case GpioBias::kPullUp: return ps::GpioWireBias::kPullUp;
        case GpioBias::kPullDown: return ps::GpioWireBias::kPullDown;
    }
    return ps::GpioWireBias::kAsIs;
}

// Maps a transport failure to the backend's codes: EOF and reset mean the
// simulator went away (kDisconnected), as ENODEV does for a vanished chip.
Status transport_error(const Status& s, const std::string& context, const char* what) {
    if (s.code() == StatusCode::kDisconnected)
        return Status(StatusCode::kDisconnected,
                      context + ": " + what + ": the simulator went away (chip gone)");
    if (s.code() == StatusCode::kTimeout)
        return Status(StatusCode::kTimeout, context + ": " + what + ": no answer from the simulator within " +
                                                std::to_string(kReplyTimeoutMs) + " ms");
    return Status(s.code(), context + ": " + what + ": " + s.message());
}

// Sends one record and waits for the reply of `type` with the same request
// id. Records of other kinds on a request connection are not expected: a
// peer that sends them is not speaking simgpio.
template <std::size_t N>
Expected<ps::GpioMessage> transact(int fd, const std::array<std::uint8_t, N>& request,
                                   ps::GpioMessageType type, std::uint32_t request_id,
                                   const std::string& context, const char* what,
                                   int timeout_ms = kReplyTimeoutMs) {
    if (Status s = send_sim_record(fd, span_of(request), timeout_ms); !s)
        return transport_error(s, context, what);
    const MonotonicUs deadline_us = monotonic_now_us() + static_cast<MonotonicUs>(timeout_ms) * 1000U;
    Record buf{};
    for (;;) {
        const MonotonicUs now = monotonic_now_us();
        if (now >= deadline_us)
            return transport_error(Status(StatusCode::kTimeout, "no reply"), context, what);
        const int left_ms = static_cast<int>((deadline_us - now + 999U) / 1000U);
        auto n = receive_sim_record(fd, buf, left_ms);
        if (!n) return transport_error(n.status(), context, what);
        auto msg = ps::decode_gpio_message(std::span<const std::uint8_t>(buf.data(), *n));
        if (!msg)
            return Status(StatusCode::kProtocol, context + ": " + what +
                                                     ": a malformed record from the simulator (" +
                                                     msg.error().message() + ")");
        const std::uint8_t got = buf[0];
        if (got == static_cast<std::uint8_t>(ps::GpioMessageType::kEdgeEvent)) {
            // Only a line connection carries events; a release waits past them.
            if (type == ps::GpioMessageType::kReleaseReply) continue;
            return Status(StatusCode::kProtocol,
                          context + ": " + what + ": an edge event where a reply was due");
        }
        if (got != static_cast<std::uint8_t>(type))
            return Status(StatusCode::kProtocol, context + ": " + what + ": the simulator answered with a " +
                                                     ps::to_string(static_cast<ps::GpioMessageType>(got)) +
                                                     " instead of a " + ps::to_string(type));
        const std::uint32_t id = std::visit(
            [](const auto& m) -> std::uint32_t {
                if constexpr (requires { m.request_id; })
                    return m.request_id;
                else
                    return 0;
            },
            *msg);
        if (id != request_id)
            return Status(StatusCode::kProtocol, context + ": " + what + ": reply to request " +
                                                     std::to_string(id) + ", expected " +
                                                     std::to_string(request_id));
        return std::move(*msg);
    }
}

// The chip connection, shared by the chip object and every line (a line
// keeps its chip open, like gpiod). The mutex makes lines usable from
// different threads, as gpiod line fds are.
struct ChipLink {
    std::mutex mutex;
    UniqueFd fd;
    std::uint32_t next_request_id = 1;
    std::string path;
    std::string what;  // "simgpio:PATH (key)", for connect messages

    std::uint32_t next_id() {
        const std::uint32_t id = next_request_id++;
        if (next_request_id == 0) next_request_id = 1;
        return id;
    }
};

class SimGpioLine final : public GpioLine {
public:
    SimGpioLine(std::shared_ptr<ChipLink> chip, UniqueFd line_fd, std::uint32_t offset, std::uint32_t handle,
                std::string name, std::string context, const GpioLineRequest& r)
        : chip_(std::move(chip)),
          fd_(std::move(line_fd)),
          offset_(offset),
          handle_(handle),
          name_(std::move(name)),
          context_(std::move(context)),
          direction_(r.direction),
          active_low_(r.active_low),
          events_(r.direction == GpioDirection::kInput && r.edge_events) {}

    // Releases the request and waits (briefly) until the simulator confirms,
    // so the line is free when this returns, as after gpiod_line_release().
    ~SimGpioLine() override {
        if (!fd_) return;
        const ps::GpioRelease release{1, static_cast<std::uint16_t>(offset_), handle_};
        (void)transact(fd_.get(), ps::encode_gpio(release), ps::GpioMessageType::kReleaseReply, 1, context_,
                       "release", kReleaseTimeoutMs);
    }
    SimGpioLine(const SimGpioLine&) = delete;
    SimGpioLine& operator=(const SimGpioLine&) = delete;

    std::uint32_t offset() const noexcept override { return offset_; }
    const std::string& name() const noexcept override { return name_; }
    GpioDirection direction() const noexcept override { return direction_; }

    Status set(bool active) override {
        if (direction_ != GpioDirection::kOutput)
            return Status(StatusCode::kBadState, context_ + ": set() on a line requested as input");
        std::lock_guard lock(chip_->mutex);
        const std::uint32_t id = chip_->next_id();
        const ps::GpioSetValue m{id, static_cast<std::uint16_t>(offset_), handle_, active != active_low_};
        auto reply = transact(chip_->fd.get(), ps::encode_gpio(m), ps::GpioMessageType::kSetReply, id,
                              context_, "set value");
        if (!reply) return reply.status();
        return check(std::get<ps::GpioValueReply>(*reply), "set value");
    }

    Expected<bool> get() override {
        std::lock_guard lock(chip_->mutex);
        const std::uint32_t id = chip_->next_id();
        const ps::GpioGetValue m{id, static_cast<std::uint16_t>(offset_), handle_};
        auto reply = transact(chip_->fd.get(), ps::encode_gpio(m), ps::GpioMessageType::kGetReply, id,
                              context_, "get value");
        if (!reply) return reply.status();
        const auto& v = std::get<ps::GpioValueReply>(*reply);
        if (Status s = check(v, "get value"); !s) return s;
        return v.level_high != active_low_;
    }

    int event_fd() const noexcept override { return events_ ? fd_.get() : -1; }

    Expected<std::size_t> read_events(std::span<GpioLineEvent> out) override {
        if (!events_) return Status(StatusCode::kBadState, context_ + ": no edge events were requested");
        std::size_t n = 0;
        Record buf{};
        while (n < out.size()) {
            auto got = receive_sim_record(fd_.get(), buf, 0);
            if (!got) {
                if (got.status().code() == StatusCode::kTimeout) break;  // nothing more pending
                return transport_error(got.status(), context_, "read events");
            }
            auto msg = ps::decode_gpio_message(std::span<const std::uint8_t>(buf.data(), *got));
            if (!msg)
                return Status(StatusCode::kProtocol,
                              context_ + ": read events: a malformed record from the simulator (" +
                                  msg.error().message() + ")");
            const auto* ev = std::get_if<ps::GpioEdgeEvent>(&*msg);
            if (ev == nullptr || ev->offset != offset_)
                return Status(
                    StatusCode::kProtocol,
                    context_ + ": read events: the simulator sent a " +
                        ps::to_string(static_cast<ps::GpioMessageType>(buf[0])) +
                        (ev != nullptr ? " for line " + std::to_string(ev->offset) : std::string()) +
                        " on this line's connection");
            // Physical edge -> logical edge, as the kernel does for an
            // active-low request.
            const bool rising_physical = ev->edge == ps::GpioWireEdge::kRising;
            out[n].edge = rising_physical != active_low_ ? GpioEdge::kRising : GpioEdge::kFalling;
            out[n].timestamp_us = ev->timestamp_us;
            ++n;
        }
        return n;
    }

private:
    Status check(const ps::GpioValueReply& v, const char* what) const {
        if (v.status == ps::GpioStatus::kOk) return Status::ok();
        return Status(v.status == ps::GpioStatus::kInvalid ? StatusCode::kBadState : StatusCode::kIo,
                      context_ + ": " + what + ": the simulator refused (" + ps::to_string(v.status) +
                          "; the request is not known to it: was the simulator restarted?)");
    }

    std::shared_ptr<ChipLink> chip_;
    UniqueFd fd_;
    std::uint32_t offset_;
    std::uint32_t handle_;
    std::string name_;
    std::string context_;
    GpioDirection direction_;
    bool active_low_;
    bool events_;
};

std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

// Levenshtein distance, case-insensitive: for "did you mean" only.
std::size_t edit_distance(std::string_view a_in, std::string_view b_in) {
    const std::string a = lower(a_in);
    const std::string b = lower(b_in);
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diag = up;
        }
    }
    return row[b.size()];
}

class SimGpioChip final : public GpioChip {
public:
    SimGpioChip(std::shared_ptr<ChipLink> link, std::string url, std::string key, std::string chip_name,
                std::string label, std::vector<std::string> names)
        : link_(std::move(link)),
          url_(std::move(url)),
          key_(std::move(key)),
          chip_name_(std::move(chip_name)),
          label_(chip_name_ + " [" + label + "]"),
          names_(std::move(names)) {}

    const std::string& url() const noexcept override { return url_; }
    const std::string& label() const noexcept override { return label_; }
    std::uint32_t line_count() const noexcept override { return static_cast<std::uint32_t>(names_.size()); }

    // Names are looked up in the table read at open, as
    // gpiod_chip_find_line() walks the line infos.
    Expected<std::uint32_t> find_line(const GpioLineRef& ref) override {
        if (ref.offset) {
            if (*ref.offset >= line_count())
                return Status(StatusCode::kNotFound, where() + ": no line " + std::to_string(*ref.offset) +
                                                         " (" + std::to_string(line_count()) +
                                                         " lines; gpioinfo " + chip_name_ + ")");
            return *ref.offset;
        }
        for (std::size_t i = 0; i < names_.size(); ++i)
            if (!names_[i].empty() && names_[i] == ref.name) return static_cast<std::uint32_t>(i);
        return Status(StatusCode::kNotFound,
                      where() + ": no line named '" + ref.name + "'" + suggestion(ref.name));
    }

    Expected<std::unique_ptr<GpioLine>> request_line(const GpioLineRequest& r) override {
        auto offset = find_line(r.line);
        if (!offset) return offset.status();
        const std::string context = where() + " line " + r.line.text();
        auto fd = connect_sim_socket(link_->path, ps::SimService::kGpio, ps::SimRole::kPeer, link_->what);
        if (!fd) return Status(fd.status().code(), context + ": " + fd.status().message());

        ps::GpioLineRequest m;
        m.request_id = 1;
        m.offset = static_cast<std::uint16_t>(*offset);
        m.output = r.direction == GpioDirection::kOutput;
        m.edge_events = r.direction == GpioDirection::kInput && r.edge_events;
        m.active_low = r.active_low;
        m.initial_high = m.output && (r.initial_active != r.active_low);
        m.bias = wire_bias(r.bias);
        m.consumer = r.consumer;  // cut at 31 bytes, as the kernel does
        auto reply =
            transact(fd->get(), ps::encode_gpio(m), ps::GpioMessageType::kLineReply, 1, context, "request");
        if (!reply) return reply.status();
        const auto& lr = std::get<ps::GpioLineReply>(*reply);
        switch (lr.status) {
            case ps::GpioStatus::kOk: break;
            case ps::GpioStatus::kBusy:
                return Status(StatusCode::kBusy,
                              context + ": in use" +
                                  (lr.text.empty() ? std::string() : " by '" + lr.text + "'") +
                                  " (gpioinfo " + chip_name_ + ")");
            case ps::GpioStatus::kNotFound:
                return Status(StatusCode::kNotFound,
                              context + ": the simulator has no such line" +
                                  (lr.text.empty() ? std::string() : " (" + lr.text + ")"));
            case ps::GpioStatus::kInvalid:
                return Status(StatusCode::kInvalidArgument,
                              context + ": the simulator refused the request" +
                                  (lr.text.empty() ? std::string() : " (" + lr.text + ")"));
        }
        if (lr.offset != *offset)
            return Status(StatusCode::kProtocol,
                          context + ": the simulator granted line " + std::to_string(lr.offset) + " instead");
        std::unique_ptr<GpioLine> line = std::make_unique<SimGpioLine>(
            link_, std::move(*fd), *offset, lr.handle, names_[*offset], context, r);
        return line;
    }

private:
    std::string where() const { return "gpio: " + url_ + (key_.empty() ? "" : " (" + key_ + ")"); }

    std::string suggestion(const std::string& wanted) const {
        std::string best;
        std::size_t best_d = std::max<std::size_t>(2, wanted.size() / 3) + 1;
        std::string all;
        for (const std::string& n : names_) {
            if (n.empty()) continue;
            all += (all.empty() ? "" : ", ") + n;
            const std::size_t d = edit_distance(wanted, n);
            if (d < best_d) {
                best_d = d;
                best = n;
            }
        }
        std::string out = " (";
        if (!best.empty()) out += "did you mean '" + best + "'? ";
        out += "the lines of " + chip_name_ + " are: " + (all.empty() ? "none named" : all) + ")";
        return out;
    }

    std::shared_ptr<ChipLink> link_;
    std::string url_;
    std::string key_;
    std::string chip_name_;
    std::string label_;
    std::vector<std::string> names_;
};

}  // namespace

Expected<std::unique_ptr<GpioChip>> open_simgpio_chip(const DeviceUrl& url, std::string_view config_key) {
    const std::string key(config_key);
    const std::string where = "gpio: cannot open " + url.text + (key.empty() ? "" : " (" + key + ")");
    const std::string path = url.field(0);
    if (path.empty() || url.fields.size() > 1)
        return Status(StatusCode::kInvalidArgument,
                      where + ": expected simgpio:PATH, e.g. simgpio:/run/emask-sim/gpio.sock");

    auto link = std::make_shared<ChipLink>();
    link->path = path;
    link->what = "gpio: " + url.text + (key.empty() ? "" : " (" + key + ")");
    auto fd = connect_sim_socket(path, ps::SimService::kGpio, ps::SimRole::kPeer, link->what);
    if (!fd) return fd.status();
    link->fd = std::move(*fd);

    const std::uint32_t id = link->next_id();
    auto reply = transact(link->fd.get(), ps::encode_gpio(ps::GpioChipInfoRequest{id}),
                          ps::GpioMessageType::kChipInfoReply, id, where, "chip info");
    if (!reply) return reply.status();
    const auto chip = std::get<ps::GpioChipInfoReply>(std::move(*reply));
    if (chip.line_count > kMaxLines)
        return Status(StatusCode::kProtocol, where + ": the simulator reports " +
                                                 std::to_string(chip.line_count) + " lines (at most " +
                                                 std::to_string(kMaxLines) + " expected)");

    std::vector<std::string> names(chip.line_count);
    for (std::uint32_t off = 0; off < chip.line_count; ++off) {
        const std::uint32_t lid = link->next_id();
        auto info = transact(link->fd.get(),
                             ps::encode_gpio(ps::GpioLineInfoRequest{lid, static_cast<std::uint16_t>(off)}),
                             ps::GpioMessageType::kLineInfoReply, lid, where, "line info");
        if (!info) return info.status();
        auto& li = std::get<ps::GpioLineInfoReply>(*info);
        if (li.status != ps::GpioStatus::kOk || li.offset != off)
            return Status(StatusCode::kProtocol, where + ": the simulator has no info for line " +
                                                     std::to_string(off) + " of the " +
                                                     std::to_string(chip.line_count) + " it reports");
        names[off] = std::move(li.name);
    }
    std::unique_ptr<GpioChip> out = std::make_unique<SimGpioChip>(std::move(link), url.text, key, chip.name,
                                                                  chip.label, std::move(names));
    return out;
}

}  // namespace emask::drivers::gpio_internal
