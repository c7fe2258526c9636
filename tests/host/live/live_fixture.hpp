// Shared fixtures of the live tests: the warp tests' synthetic head and a
// one-kernel map, and the offline warp of the same frames as the oracle.
#pragma once

#include <string>
#include <vector>

#include "synthetic_model.hpp"
#include "warp/map_file.hpp"

namespace emask::host::live::test {

// One explicit kernel (id 1) at θ = 0, Y = 50 mm, radius 20 mm, gain
// 1 mm per px in s and −1 mm per px in y; `extra` is appended (e.g.
// "neutral_frame = 2" must go before the tables: use `head`).
inline std::string one_kernel_map_text(const std::string& head = "") {
    return "fps = 30\n" + head +
           "\n[defaults]\nradius_mm = 20.0\ngain = [1.0, -1.0]\n"
           "[lost]\npolicy = \"hold\"\n"
           "[[spot]]\nid = 1\ntheta_deg = 0.0\ny_mm = 50.0\n";
}

inline warp::WarpMap one_kernel_map(const std::string& head = "") {
    auto m = warp::parse_map(one_kernel_map_text(head), "test-map.toml");
    if (!m) throw std::runtime_error(m.error().message());
    return *m;
}

}  // namespace emask::host::live::test
