// Registration of the `emask` subcommands. Each subcommand lives in its own
// file and adds itself to the CLI11 app; main() only wires them together.
#pragma once

#include <CLI/CLI.hpp>

namespace emask::host {

// `emask protocol descriptor|capacity|selftest`
void add_protocol_command(CLI::App& app);

// `emask track --frames ... (--init spots.csv | --auto N) --out tracks.csv`
void add_track_command(CLI::App& app);

// `emask slitscan --frames ... --angles angles.csv --columns N [--slit-x X] --out pano.png`
void add_slitscan_command(CLI::App& app);

// `emask model info|heal|filter|mesh|sobel --in FILE [--texture PNG] --out FILE [params]`
// (cli/model_command.cpp)
void add_model_command(CLI::App& app);

// `emask model airbrush|blend ...`: the texture tools, added under the `model`
// subcommand (which must already exist) (cli/model_texture_command.cpp)
void add_model_texture_commands(CLI::App& app);

// `emask warp --model DIR|FILE --tracks tracks.csv --map map.toml --out DIR ...`
// (cli/warp_command.cpp)
void add_warp_command(CLI::App& app);

// `emask render ...`, `emask plot ...` (cli/render_command.cpp)
void add_render_command(CLI::App& app);

// `emask devices|status|scan|sessions|stop`: the appliance over USB-HID
// (cli/device_*.cpp)
void add_device_commands(CLI::App& app);

// `emask view`: the live viewer window (cli/view_command.cpp)
void add_view_command(CLI::App& app);

}  // namespace emask::host
