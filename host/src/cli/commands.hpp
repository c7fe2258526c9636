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

}  // namespace emask::host
