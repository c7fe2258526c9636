#include "sim_status.hpp"

#include <cstdlib>
#include <sstream>

namespace emask::firmware::daemon::testing {
namespace {

using drivers::Status;
using drivers::StatusCode;

// "key=value" words after the first word of a line.
std::map<std::string, std::string> key_values(const std::string& line, std::string& first) {
    std::istringstream is(line);
    is >> first;
    std::map<std::string, std::string> out;
    std::string word;
    while (is >> word) {
        const auto eq = word.find('=');
        if (eq != std::string::npos) out[word.substr(0, eq)] = word.substr(eq + 1);
    }
    return out;
}

bool to_double(const std::map<std::string, std::string>& kv, const std::string& key, double& out) {
    const auto it = kv.find(key);
    if (it == kv.end()) return false;
    char* end = nullptr;
    out = std::strtod(it->second.c_str(), &end);
    return end != it->second.c_str() && *end == '\0';
}

}  // namespace

bool SimStatus::any_light_output_on() const {
    for (const auto& [name, light] : lights)
        if (light.output_on) return true;
    return false;
}

drivers::Expected<SimStatus> parse_sim_status(const std::vector<std::string>& lines) {
    SimStatus s;
    bool turntable = false;
    for (const std::string& line : lines) {
        std::string first;
        const auto kv = key_values(line, first);
        if (first == "turntable") {
            if (!to_double(kv, "angle_deg", s.angle_deg) ||
                !to_double(kv, "velocity_deg_per_s", s.velocity_deg_per_s))
                return Status(StatusCode::kProtocol, "sim status: bad turntable line: " + line);
            turntable = true;
        } else if (first.rfind("light.", 0) == 0) {
            SimLight l;
            double intensity = 0;
            if (!kv.count("enabled") || !kv.count("output_on") ||
                !to_double(kv, "intensity_permille", intensity))
                return Status(StatusCode::kProtocol, "sim status: bad light line: " + line);
            l.enabled = kv.at("enabled") == "1";
            l.output_on = kv.at("output_on") == "1";
            l.intensity_permille = static_cast<int>(intensity);
            l.strobe = kv.count("strobe") ? kv.at("strobe") : std::string();
            s.lights[first.substr(6)] = l;
        } else if (first == "gpio") {
            for (const auto& [name, level] : kv) s.gpio[name] = level == "1";
        }
    }
    if (!turntable) return Status(StatusCode::kProtocol, "sim status: no turntable line");
    return s;
}

drivers::Expected<SimStatus> sim_status(const sim::testing::SimProcess& sim) {
    auto lines = sim.ctl("status");
    if (!lines) return Status(lines.status().code(), "sim ctl status: " + lines.status().message());
    return parse_sim_status(*lines);
}

}  // namespace emask::firmware::daemon::testing
