// What the kernel-in-the-loop scenarios share (docs/testing.md, tier 3):
// the board they run (boards/sim-kernel/board.toml), the gadget's serial,
// shell steps inside the guest, and the summary the guest hands back to the
// host's CTest.
#pragma once

#include <cstdint>
#include <string>

namespace emask::kernel {

// The few board facts the backend tests check against.
struct Board {
    std::string file;        // the board file (EMASK_KERNEL_BOARD_FILE)
    std::string camera_url;  // camera.device
    std::uint32_t width_px = 0;
    std::uint32_t height_px = 0;
    std::uint32_t frame_duration_us = 0;  // 1 / camera.tracking.frame_rate_hz
};

// Reads the board file; a missing or broken one is a fatal test error
// (the test using it fails naming the key).
Board kernel_board();

// The serial number run-suite gave the gadget ($EMASK_KERNEL_SERIAL).
std::string kernel_serial();

// Runs `command` with /bin/sh; true when it exits 0. Its output goes to
// the suite's log.
bool run_shell(const std::string& command);

// Runs `command` with /bin/sh and returns its standard output.
std::string shell_output(const std::string& command);

}  // namespace emask::kernel
