// Starts and stops every virtual device of the simulated appliance from a
// SimConfig. The one place that knows all of them.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/sim/world.hpp"
#include "sim_config.hpp"

namespace emask::sim::app {

class Devices {
public:
    // Starts them in dependency order (bus and lines first, camera last).
    // Errors: the first device that fails, naming its endpoint; the ones
    // already started are stopped again.
    static drivers::Expected<std::unique_ptr<Devices>> start(World& world, const SimConfig& config);
    ~Devices();  // stops in reverse order

    // Every endpoint as (key, value), for the console and endpoints.json.
    std::vector<std::pair<std::string, std::string>> endpoints() const;

    struct Impl;

private:
    explicit Devices(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::sim::app
