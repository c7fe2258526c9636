// The libgpiod 1.6 backend (C API, uAPI v1): gpiod:<chip>, where <chip> is
// anything gpiod_chip_open_lookup() accepts: a name (gpiochip0), a path
// (/dev/gpiochip0), a label (pinctrl-bcm2711) or a number (0).
#pragma once

#include <memory>
#include <string_view>

#include "emask/drivers/gpio.hpp"

namespace emask::drivers::gpio_internal {

// Errors as open_gpio_chip().
Expected<std::unique_ptr<GpioChip>> open_gpiod_chip(const DeviceUrl& url, std::string_view config_key);

}  // namespace emask::drivers::gpio_internal
