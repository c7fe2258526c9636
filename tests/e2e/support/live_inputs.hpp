// The head model and warp map `emask track --live` needs, made from the
// simulated subject by the same tools the demo uses (docs/host-simtools.md):
// emask-sim-head writes a clean virtual Cyberware scan of the subject and its
// texture; emask-sim-performance (one frame) writes the facial landmarks of
// the tracking camera's view, which lay out the map automatically
// (docs/host-warp.md). Built once into the build tree and reused by every
// scenario (they do not change between runs).
#pragma once

#include <string>
#include <vector>

#include "emask/drivers/status.hpp"

#ifndef EMASK_SIM_HEAD_BINARY
#define EMASK_SIM_HEAD_BINARY ""
#endif
#ifndef EMASK_SIM_PERFORMANCE_BINARY
#define EMASK_SIM_PERFORMANCE_BINARY ""
#endif
#ifndef EMASK_E2E_WORK_DIR
#define EMASK_E2E_WORK_DIR "/tmp"
#endif

namespace emask::e2e {

struct LiveInputs {
    std::string model;    // head.cyb (a Cyberware file: `--model`)
    std::string texture;  // head.png (`--texture`)
    std::string map;      // map.toml (`--map`)
};

// Makes them (or finds them made) under EMASK_E2E_WORK_DIR/live-inputs.
// Errors: kInvalidArgument (a tool not built), kIo naming the tool that
// failed, with its output.
drivers::Expected<LiveInputs> live_inputs();

// `emask track --live` with these inputs into `out_dir`, for `duration_s`,
// 60 Hz, 64 automatic seeds (the arguments after the command name).
std::vector<std::string> track_live_args(const LiveInputs& in, const std::string& out_dir, double duration_s);

}  // namespace emask::e2e
