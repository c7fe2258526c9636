// `emaskd --check`: validate the board config (done by the caller) and probe
// every device it names, without moving anything or switching a light on.
#pragma once

#include <cstdio>

#include "emask/firmware/board_config.hpp"

namespace emask::firmware::daemon {

// Prints one line per device ("ok    can  simcan:/...: drive node 1 running"
// or "FAIL  light  light.modbus: ... timed out") and a summary. Returns 0
// when every device answered, 1 otherwise.
int check_devices(const BoardConfig& config, std::FILE* out);

}  // namespace emask::firmware::daemon
