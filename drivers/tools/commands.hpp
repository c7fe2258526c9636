// Subcommands of emask-hw, the bring-up tool: one file per device class, each
// adding itself to the CLI11 app. Every subcommand explains a failure plainly
// (which device, which URL, what to check) and exits non-zero; none crashes.
#pragma once

#include <CLI/CLI.hpp>

namespace emask::hw {

void add_camera_command(CLI::App& app);     // emask-hw camera list|capture
void add_gpio_command(CLI::App& app);       // emask-hw gpio get|set|watch
void add_light_command(CLI::App& app);      // emask-hw light status|set|strobe
void add_can_command(CLI::App& app);        // emask-hw can dump|send
void add_turntable_command(CLI::App& app);  // emask-hw turntable enable|home|spin|goto|stop|status
void add_hid_command(CLI::App& app);        // emask-hw hid list

}  // namespace emask::hw
