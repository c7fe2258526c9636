// The simulator's own view of the world, from its control socket's `status`
// command (tests/sim/app/control_server.cpp):
//   turntable t_us=... angle_deg=... velocity_deg_per_s=...
//   light.coax enabled=1 output_on=1 intensity_permille=500 strobe=... width_us=... temperature_c=...
//   faults=0x0 gpio ESTOP=0 START_BUTTON=0 ...
#pragma once

#include <map>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"
#include "sim_process.hpp"

namespace emask::firmware::daemon::testing {

struct SimLight {
    bool enabled = false;
    bool output_on = false;
    int intensity_permille = 0;
    std::string strobe;
};

struct SimStatus {
    double angle_deg = 0;
    double velocity_deg_per_s = 0;
    std::map<std::string, SimLight> lights;  // "coax", "photo", "line"
    std::map<std::string, bool> gpio;        // line name -> level

    bool any_light_output_on() const;
};

// Errors: kProtocol naming the line or field that does not parse, or a
// missing turntable line.
drivers::Expected<SimStatus> parse_sim_status(const std::vector<std::string>& lines);
drivers::Expected<SimStatus> sim_status(const sim::testing::SimProcess& sim);

}  // namespace emask::firmware::daemon::testing
