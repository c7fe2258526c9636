#include "kernel_guest.hpp"

#include <gtest/gtest.h>

#include <toml++/toml.h>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace emask::kernel {

Board kernel_board() {
    Board b;
    b.file = EMASK_KERNEL_BOARD_FILE;
    toml::table t;
    try {
        t = toml::parse_file(b.file);
    } catch (const toml::parse_error& e) {
        ADD_FAILURE() << b.file << ": " << e.description();
        return b;
    }
    b.camera_url = t.at_path("camera.device").value_or(std::string());
    b.width_px = t.at_path("camera.width_px").value_or(0U);
    b.height_px = t.at_path("camera.height_px").value_or(0U);
    const double fps = t.at_path("camera.tracking.frame_rate_hz").value_or(0.0);
    if (fps > 0) b.frame_duration_us = static_cast<std::uint32_t>(std::lround(1e6 / fps));
    if (b.camera_url.empty() || b.width_px == 0 || b.height_px == 0 || b.frame_duration_us == 0)
        ADD_FAILURE() << b.file << ": camera.device, camera.width_px, camera.height_px or "
                      << "camera.tracking.frame_rate_hz missing";
    return b;
}

std::string kernel_serial() {
    const char* s = std::getenv("EMASK_KERNEL_SERIAL");
    return s != nullptr && *s != '\0' ? s : "kernel-suite";
}

bool run_shell(const std::string& command) {
    std::fflush(stdout);
    return std::system(command.c_str()) == 0;
}

std::string shell_output(const std::string& command) {
    std::string out;
    FILE* p = ::popen(command.c_str(), "r");
    if (p == nullptr) return out;
    std::array<char, 4096> buf{};
    std::size_t n = 0;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
    ::pclose(p);
    return out;
}

}  // namespace emask::kernel
