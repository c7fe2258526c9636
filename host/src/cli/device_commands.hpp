// The device command groups, each in its own file; add_device_commands()
// (device_commands.cpp, declared in commands.hpp) registers them all.
#pragma once

#include <CLI/CLI.hpp>

namespace emask::host::cli {

void add_devices_command(CLI::App& app);   // device_list_command.cpp
void add_status_command(CLI::App& app);    // device_status_command.cpp
void add_scan_command(CLI::App& app);      // device_scan_command.cpp
void add_sessions_command(CLI::App& app);  // device_sessions_command.cpp
void add_stop_commands(CLI::App& app);     // device_control_command.cpp: stop, clear-fault

}  // namespace emask::host::cli
