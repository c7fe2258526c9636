// The simulator backend: simgpio:PATH, the virtual GPIO chip of emask-sim
// on a Unix SOCK_SEQPACKET socket (docs/sim/gpio.md).
//
// It is built to behave like the libgpiod backend: one connection for the
// chip (info, names, values) and one connection per requested line, which
// holds the request (closing it releases the line, as closing a gpiod
// request fd does) and carries that line's edge events, so event_fd() is
// readable exactly when that line has events. active_low is applied here,
// the simulator only deals in physical levels. Timestamps come from the
// simulator (when the level changed), on CLOCK_MONOTONIC.
#pragma once

#include <memory>
#include <string_view>

#include "emask/drivers/gpio.hpp"

namespace emask::drivers::gpio_internal {

// Errors as open_gpio_chip(), plus those of connect_sim_socket() (kNotFound
// "is emask-sim running?", kProtocol for a socket of another service) and
// kProtocol/kTimeout when the simulator answers the chip query wrongly or
// not at all.
Expected<std::unique_ptr<GpioChip>> open_simgpio_chip(const DeviceUrl& url, std::string_view config_key);

}  // namespace emask::drivers::gpio_internal
