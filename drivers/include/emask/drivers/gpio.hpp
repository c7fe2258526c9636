// Gpio: the appliance's named digital lines (light and projector enables,
// the strobe, the status LED, the e-stop and start button inputs).
//
// Two layers:
//   GpioChip / GpioLine   one backend per URL scheme, raw lines by name or
//                         offset (what `emask-hw gpio` uses):
//                           gpiod:gpiochip0      libgpiod 1.6 (uAPI v1)
//                           simgpio:PATH         the simulator (docs/sim/gpio.md)
//   Gpio                  the board's roles on top of any GpioChip: config
//                         validation, one pollable event fd, timestamps,
//                         debounce and lost-event accounting. Written once,
//                         so every backend behaves the same.
//
// Values are logical: "active" is 1 after active_low is applied.
// Timestamps are CLOCK_MONOTONIC microseconds (libgpiod 1.6 uses uAPI v1,
// which the kernel stamps with CLOCK_MONOTONIC since 5.7).
#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/device_url.hpp"
#include "emask/drivers/status.hpp"
#include "emask/drivers/unique_fd.hpp"

namespace emask::drivers {

enum class GpioRole : std::uint8_t {
    kLightEnable,      // output: power to the lights (mandatory)
    kStrobe,           // output: light strobe
    kProjectorEnable,  // output
    kStatusLed,        // output
    kEstop,            // input with edge events (mandatory: the safety input)
    kStartButton,      // input with edge events
};
inline constexpr std::size_t kGpioRoleCount = 6;
inline constexpr std::array<GpioRole, kGpioRoleCount> kAllGpioRoles{
    GpioRole::kLightEnable, GpioRole::kStrobe, GpioRole::kProjectorEnable,
    GpioRole::kStatusLed,   GpioRole::kEstop,  GpioRole::kStartButton};

// "light_enable", "strobe", "projector_enable", "status_led", "estop", "start_button".
const char* to_string(GpioRole role) noexcept;
std::optional<GpioRole> gpio_role_from_string(std::string_view name) noexcept;
bool is_output_role(GpioRole role) noexcept;
bool is_mandatory_role(GpioRole role) noexcept;

enum class GpioDirection : std::uint8_t { kInput, kOutput };
enum class GpioBias : std::uint8_t { kAsIs, kDisabled, kPullUp, kPullDown };
const char* to_string(GpioBias bias) noexcept;  // "as-is", "disabled", "pull-up", "pull-down"
std::optional<GpioBias> gpio_bias_from_string(std::string_view name) noexcept;

// A line on a chip, by name (as gpioinfo shows it, e.g. "GPIO17") or by offset.
struct GpioLineRef {
    std::string name;                     // empty when given by offset
    std::optional<std::uint32_t> offset;  // set when given by offset
    std::string text() const;             // "GPIO17" or "17", for messages
    friend bool operator==(const GpioLineRef&, const GpioLineRef&) = default;
};

// "17" -> offset 17; anything else non-empty -> a name. Errors
// (kInvalidArgument, naming `what`): empty, or a number above 65535.
Expected<GpioLineRef> parse_gpio_line(std::string_view text, std::string_view what);

// One role's line as the board config describes it.
struct GpioLineConfig {
    GpioLineRef line;
    bool active_low = false;
    GpioBias bias = GpioBias::kAsIs;
    // If the board config states a direction it must match the role's.
    std::optional<GpioDirection> direction;
    // Outputs only: the logical value at request time (default inactive).
    std::optional<bool> initial_active;
    // Inputs only: edges closer than this to the last accepted one are
    // held back (uAPI v1 has no kernel debounce, so it is done here).
    std::uint32_t debounce_us = 0;
};

// Filled by the firmware's board-config reader (no parsing here).
struct GpioConfig {
    std::string consumer = "emask";  // shown by gpioinfo as the line's user
    std::array<std::optional<GpioLineConfig>, kGpioRoleCount> roles{};

    void set(GpioRole role, GpioLineConfig line) { roles[static_cast<std::size_t>(role)] = std::move(line); }
    const GpioLineConfig* find(GpioRole role) const {
        const auto& r = roles[static_cast<std::size_t>(role)];
        return r ? &*r : nullptr;
    }
};

// Checks a config before any line is touched. Errors (kInvalidArgument, the
// message naming `config_key` and the role, e.g. "gpio.estop"): a mandatory
// role missing, an empty line, two roles on the same line, a direction that
// contradicts the role (an input role configured as output or vice versa),
// initial_active on an input, debounce on an output, an empty consumer.
Status validate_gpio_config(const GpioConfig& config, std::string_view config_key);

// ---- Backend layer -------------------------------------------------------

// Logical edge: kRising = became active, kFalling = became inactive.
enum class GpioEdge : std::uint8_t { kRising, kFalling };
const char* to_string(GpioEdge edge) noexcept;

struct GpioLineEvent {
    GpioEdge edge = GpioEdge::kRising;
    MonotonicUs timestamp_us = 0;  // kernel time of the edge
};

struct GpioLineRequest {
    GpioLineRef line;
    std::string consumer = "emask";
    GpioDirection direction = GpioDirection::kInput;
    bool edge_events = false;  // inputs: both edges
    bool active_low = false;
    GpioBias bias = GpioBias::kAsIs;
    bool initial_active = false;  // outputs
};

// One requested line; released when destroyed. It keeps its chip open.
class GpioLine {
public:
    virtual ~GpioLine() = default;
    virtual std::uint32_t offset() const noexcept = 0;
    virtual const std::string& name() const noexcept = 0;  // may be empty (unnamed line)
    virtual GpioDirection direction() const noexcept = 0;
    // Outputs only (kBadState on an input). Errors: kIo, kDisconnected.
    virtual Status set(bool active) = 0;
    // The logical level (inputs and outputs). Errors: kIo, kDisconnected.
    virtual Expected<bool> get() = 0;
    // Readable when edge events are pending; -1 without edge events. Each
    // event line has its own descriptor.
    virtual int event_fd() const noexcept = 0;
    // Reads the events pending now, without waiting (0 when none).
    // Errors: kBadState (no edge events requested), kIo.
    virtual Expected<std::size_t> read_events(std::span<GpioLineEvent> out) = 0;
};

class GpioChip {
public:
    virtual ~GpioChip() = default;
    virtual const std::string& url() const noexcept = 0;
    virtual const std::string& label() const noexcept = 0;  // e.g. "gpiochip0 [pinctrl-bcm2711]"
    virtual std::uint32_t line_count() const noexcept = 0;
    // The offset a name or offset refers to. Errors: kNotFound (naming the
    // chip and suggesting gpioinfo).
    virtual Expected<std::uint32_t> find_line(const GpioLineRef& line) = 0;
    // Errors: kNotFound (no such line name/offset, naming the chip and
    // suggesting gpioinfo), kBusy (used by another consumer), kPermission,
    // kInvalidArgument (a flag the kernel refused, e.g. bias on an old kernel).
    virtual Expected<std::unique_ptr<GpioLine>> request_line(const GpioLineRequest& request) = 0;
};

// The chip a URL names. `config_key` names where the URL came from.
// Errors: kInvalidArgument (unknown scheme, listing the known ones),
// kNotFound (no such chip: names it and the key, suggests gpioinfo),
// kPermission.
Expected<std::unique_ptr<GpioChip>> open_gpio_chip(const DeviceUrl& url, std::string_view config_key);

// ---- Role layer ----------------------------------------------------------

struct GpioEvent {
    GpioRole role = GpioRole::kEstop;
    GpioEdge edge = GpioEdge::kRising;
    MonotonicUs timestamp_us = 0;
    // At least one edge before this one was lost (see GpioStats).
    bool after_loss = false;
};

struct GpioStats {
    std::uint64_t events = 0;     // delivered
    std::uint64_t debounced = 0;  // raw edges held back by debounce
    // Two raw edges of the same kind in a row: the one between was lost
    // (kernel FIFO overflow) or the line bounced faster than the kernel read
    // its level. uAPI v1 has no sequence numbers, so this is the only sign.
    std::uint64_t suspected_lost = 0;
    // Reads that filled the whole batch: the 16-event kernel FIFO may have
    // overflowed silently. Read events promptly.
    std::uint64_t full_reads = 0;
    std::uint64_t queue_overflows = 0;  // events dropped because wait_event() was not called
};

class Gpio {
public:
    // Validates `config` (validate_gpio_config), requests every configured
    // role's line on `chip` (outputs at their initial value), and checks that
    // no two roles resolved to the same offset. Errors: as
    // validate_gpio_config and GpioChip::request_line, prefixed with
    // "<config_key>.<role>".
    static Expected<std::unique_ptr<Gpio>> create(std::unique_ptr<GpioChip> chip, const GpioConfig& config,
                                                  std::string_view config_key);
    ~Gpio();
    Gpio(const Gpio&) = delete;
    Gpio& operator=(const Gpio&) = delete;

    bool has(GpioRole role) const noexcept;
    // Errors: kInvalidArgument (role not configured, or an input role),
    // and the line's own errors.
    Status set(GpioRole role, bool active);
    // Errors: kInvalidArgument (role not configured), the line's own errors.
    Expected<bool> get(GpioRole role);

    // One descriptor for the firmware's poll loop: readable when any input
    // role has an edge pending. After it fires call poll_events(). With
    // debounce, also wake by next_deadline_us() to deliver a settled edge.
    int event_fd() const noexcept { return epoll_.get(); }
    std::optional<MonotonicUs> next_deadline_us() const noexcept;
    // The next event, waiting at most `timeout`. Errors: kTimeout, kIo.
    Expected<GpioEvent> wait_event(std::chrono::milliseconds timeout);
    // Events available now, without waiting. Errors: kIo.
    Expected<std::size_t> poll_events(std::span<GpioEvent> out);

    GpioStats stats() const noexcept { return stats_; }
    const GpioChip& chip() const noexcept { return *chip_; }

private:
    struct Role;
    Gpio(std::unique_ptr<GpioChip> chip, std::string config_key);
    Status collect(MonotonicUs now_us);  // reads pending edges (and settled debounces) into the queue
    void push(const GpioEvent& event) noexcept;
    GpioEvent pop() noexcept;

    std::unique_ptr<GpioChip> chip_;
    std::string config_key_;
    std::array<std::unique_ptr<Role>, kGpioRoleCount> roles_;
    UniqueFd epoll_;
    static constexpr std::size_t kQueueCapacity = 64;
    std::array<GpioEvent, kQueueCapacity> queue_{};
    std::size_t queue_head_ = 0;
    std::size_t queue_size_ = 0;
    GpioStats stats_{};
};

// The chip named by `url` with the roles of `config` requested: the call
// the firmware makes. Errors: as open_gpio_chip and Gpio::create.
Expected<std::unique_ptr<Gpio>> open_gpio(const DeviceUrl& url, const GpioConfig& config,
                                          std::string_view config_key);

}  // namespace emask::drivers
