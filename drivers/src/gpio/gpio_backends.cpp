// Scheme -> GPIO backend: the one place that knows which exist.
#include <array>
#include <string>

#include "emask/drivers/gpio.hpp"
#include "gpio/gpiod_chip.hpp"
#include "gpio/simgpio_chip.hpp"

namespace emask::drivers {
namespace {

struct GpioBackend {
    std::string_view scheme;
    std::string_view example;
    Expected<std::unique_ptr<GpioChip>> (*open)(const DeviceUrl& url, std::string_view config_key);
};

constexpr std::array kBackends{
    GpioBackend{"gpiod", "gpiod:gpiochip0", gpio_internal::open_gpiod_chip},
    GpioBackend{"simgpio", "simgpio:/run/emask-sim/gpio.sock", gpio_internal::open_simgpio_chip},
};

}  // namespace

Expected<std::unique_ptr<GpioChip>> open_gpio_chip(const DeviceUrl& url, std::string_view config_key) {
    for (const GpioBackend& b : kBackends) {
        if (b.scheme == url.scheme) return b.open(url, config_key);
    }
    std::string known;
    for (const GpioBackend& b : kBackends)
        known += (known.empty() ? "" : ", ") + std::string(b.scheme) + " (" + std::string(b.example) + ")";
    return Status(StatusCode::kInvalidArgument, (config_key.empty() ? url.text : std::string(config_key)) +
                                                    ": unknown GPIO scheme '" + url.scheme +
                                                    "' (known: " + known + ")");
}

Expected<std::unique_ptr<Gpio>> open_gpio(const DeviceUrl& url, const GpioConfig& config,
                                          std::string_view config_key) {
    // Check the config before touching the hardware.
    if (Status s = validate_gpio_config(config, config_key); !s) return s;
    auto chip = open_gpio_chip(url, config_key);
    if (!chip) return chip.status();
    return Gpio::create(std::move(*chip), config, config_key);
}

}  // namespace emask::drivers
