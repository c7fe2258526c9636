#include "gpio/gpiod_chip.hpp"

#include <gpiod.h>
#include <poll.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

namespace emask::drivers::gpio_internal {
namespace {

using ChipHandle = std::shared_ptr<gpiod_chip>;

std::string errno_text(int err) { return std::strerror(err); }

int request_flags(const GpioLineRequest& r) noexcept {
    int flags = r.active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
    switch (r.bias) {
        case GpioBias::kAsIs: break;
        case GpioBias::kDisabled: flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE; break;
        case GpioBias::kPullUp: flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP; break;
        case GpioBias::kPullDown: flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN; break;
    }
    return flags;
}

class GpiodLine final : public GpioLine {
public:
    GpiodLine(ChipHandle chip, gpiod_line* line, std::string context, GpioDirection direction, bool events)
        : chip_(std::move(chip)),
          line_(line),
          name_(gpiod_line_name(line) != nullptr ? gpiod_line_name(line) : ""),
          context_(std::move(context)),
          direction_(direction),
          events_(events) {}
    // Releases the request; the chip stays open while any line holds it.
    ~GpiodLine() override { gpiod_line_release(line_); }
    GpiodLine(const GpiodLine&) = delete;
    GpiodLine& operator=(const GpiodLine&) = delete;

    std::uint32_t offset() const noexcept override { return gpiod_line_offset(line_); }
    const std::string& name() const noexcept override { return name_; }
    GpioDirection direction() const noexcept override { return direction_; }

    Status set(bool active) override {
        if (direction_ != GpioDirection::kOutput)
            return Status(StatusCode::kBadState, context_ + ": set() on a line requested as input");
        if (gpiod_line_set_value(line_, active ? 1 : 0) < 0) return error(errno, "set value");
        return Status::ok();
    }

    Expected<bool> get() override {
        const int v = gpiod_line_get_value(line_);
        if (v < 0) return error(errno, "get value");
        return v == 1;
    }

    int event_fd() const noexcept override { return events_ ? gpiod_line_event_get_fd(line_) : -1; }

    Expected<std::size_t> read_events(std::span<GpioLineEvent> out) override {
        if (!events_) return Status(StatusCode::kBadState, context_ + ": no edge events were requested");
        if (out.empty()) return std::size_t{0};
        // gpiod_line_event_read*() block when nothing is pending: look first.
        pollfd p{gpiod_line_event_get_fd(line_), POLLIN, 0};
        const int ready = ::poll(&p, 1, 0);
        if (ready < 0) return error(errno, "poll");
        if (ready == 0 || (p.revents & POLLIN) == 0) return std::size_t{0};
        std::array<gpiod_line_event, 16> raw{};
        const unsigned int want = static_cast<unsigned int>(std::min(out.size(), raw.size()));
        const int n = gpiod_line_event_read_fd_multiple(p.fd, raw.data(), want);
        if (n < 0) return error(errno, "read events");
        for (int i = 0; i < n; ++i) {
            out[static_cast<std::size_t>(i)].edge =
                raw[static_cast<std::size_t>(i)].event_type == GPIOD_LINE_EVENT_RISING_EDGE
                    ? GpioEdge::kRising
                    : GpioEdge::kFalling;
            // uAPI v1 stamps with CLOCK_MONOTONIC since kernel 5.7.
            out[static_cast<std::size_t>(i)].timestamp_us =
                timespec_to_us(raw[static_cast<std::size_t>(i)].ts);
        }
        return static_cast<std::size_t>(n);
    }

private:
    Status error(int err, const char* what) const {
        if (err == ENODEV) return Status(StatusCode::kDisconnected, context_ + ": " + what + ": chip gone");
        return Status::from_errno(err, context_ + ": " + what);
    }

    ChipHandle chip_;
    gpiod_line* line_;
    std::string name_;
    std::string context_;
    GpioDirection direction_;
    bool events_;
};

class GpiodChip final : public GpioChip {
public:
    GpiodChip(ChipHandle chip, std::string url, std::string key)
        : chip_(std::move(chip)), url_(std::move(url)), key_(std::move(key)) {
        label_ = std::string(gpiod_chip_name(chip_.get())) + " [" + gpiod_chip_label(chip_.get()) + "]";
        name_ = gpiod_chip_name(chip_.get());
    }

    const std::string& url() const noexcept override { return url_; }
    const std::string& label() const noexcept override { return label_; }
    std::uint32_t line_count() const noexcept override { return gpiod_chip_num_lines(chip_.get()); }

    Expected<std::uint32_t> find_line(const GpioLineRef& ref) override {
        if (ref.offset) {
            if (*ref.offset >= line_count())
                return Status(StatusCode::kNotFound, where() + ": no line " + std::to_string(*ref.offset) +
                                                         " (" + std::to_string(line_count()) +
                                                         " lines; gpioinfo " + name_ + ")");
            return *ref.offset;
        }
        gpiod_line* line = gpiod_chip_find_line(chip_.get(), ref.name.c_str());
        if (line == nullptr) {
            const int err = errno;
            if (err == ENOENT || err == 0)
                return Status(StatusCode::kNotFound, where() + ": no line named '" + ref.name +
                                                         "' (gpioinfo " + name_ + " lists the names)");
            return Status::from_errno(err, where() + ": find line '" + ref.name + "'");
        }
        return gpiod_line_offset(line);
    }

    Expected<std::unique_ptr<GpioLine>> request_line(const GpioLineRequest& r) override {
        auto offset = find_line(r.line);
        if (!offset) return offset.status();
        const std::string context = where() + " line " + r.line.text();
        gpiod_line* line = gpiod_chip_get_line(chip_.get(), *offset);
        if (line == nullptr) return Status::from_errno(errno, context + ": get line");
        gpiod_line_request_config cfg{};
        cfg.consumer = r.consumer.c_str();
        cfg.flags = request_flags(r);
        bool events = false;
        if (r.direction == GpioDirection::kOutput) {
            cfg.request_type = GPIOD_LINE_REQUEST_DIRECTION_OUTPUT;
        } else if (r.edge_events) {
            cfg.request_type = GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES;
            events = true;
        } else {
            cfg.request_type = GPIOD_LINE_REQUEST_DIRECTION_INPUT;
        }
        if (gpiod_line_request(line, &cfg, r.initial_active ? 1 : 0) < 0) {
            const int err = errno;
            if (err == EBUSY) {
                const char* user = gpiod_line_consumer(line);
                return Status(StatusCode::kBusy,
                              context + ": in use" +
                                  (user != nullptr ? std::string(" by '") + user + "'" : "") + " (gpioinfo " +
                                  name_ + ")");
            }
            if (err == EINVAL)
                return Status(StatusCode::kInvalidArgument,
                              context + ": the kernel refused the request flags (bias needs kernel >= 5.5)");
            return Status::from_errno(err, context + ": request");
        }
        std::unique_ptr<GpioLine> out =
            std::make_unique<GpiodLine>(chip_, line, context, r.direction, events);
        return out;
    }

private:
    std::string where() const { return "gpio: " + url_ + (key_.empty() ? "" : " (" + key_ + ")"); }

    ChipHandle chip_;
    std::string url_;
    std::string key_;
    std::string label_;
    std::string name_;
};

}  // namespace

Expected<std::unique_ptr<GpioChip>> open_gpiod_chip(const DeviceUrl& url, std::string_view config_key) {
    const std::string where =
        "gpio: cannot open " + url.text + (config_key.empty() ? "" : " (" + std::string(config_key) + ")");
    const std::string chip_name = url.field(0);
    if (chip_name.empty() || url.fields.size() > 1)
        return Status(StatusCode::kInvalidArgument,
                      where + ": expected gpiod:gpiochip0 (or a label or path)");
    errno = 0;
    gpiod_chip* raw = gpiod_chip_open_lookup(chip_name.c_str());
    if (raw == nullptr) {
        const int err = errno != 0 ? errno : ENOENT;
        switch (err) {
            case ENOENT:
            case ENODEV:
                return Status(StatusCode::kNotFound, where + ": no GPIO chip '" + chip_name +
                                                         "' (gpioinfo lists the chips and their lines)");
            case EACCES:
            case EPERM:
                return Status(
                    StatusCode::kPermission,
                    where + ": permission denied (is the user in group 'gpio'? ls -l /dev/gpiochip*)");
            case ENOTTY:
            case EINVAL:
                return Status(StatusCode::kUnsupported,
                              where + ": '" + chip_name + "' is not a GPIO chip (gpioinfo lists the chips)");
            default: return Status(StatusCode::kIo, where + ": " + errno_text(err));
        }
    }
    ChipHandle chip(raw, gpiod_chip_close);
    std::unique_ptr<GpioChip> out =
        std::make_unique<GpiodChip>(std::move(chip), url.text, std::string(config_key));
    return out;
}

}  // namespace emask::drivers::gpio_internal
