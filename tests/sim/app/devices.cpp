#include "devices.hpp"

namespace emask::sim::app {

struct Devices::Impl {
    std::vector<std::pair<std::string, std::string>> endpoints;
};

drivers::Expected<std::unique_ptr<Devices>> Devices::start(World& world, const SimConfig& config) {
    (void)world;
    auto impl = std::make_unique<Impl>();
    impl->endpoints.emplace_back("can", config.can_path);
    return std::unique_ptr<Devices>(new Devices(std::move(impl)));
}

Devices::Devices(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Devices::~Devices() = default;

std::vector<std::pair<std::string, std::string>> Devices::endpoints() const { return impl_->endpoints; }

}  // namespace emask::sim::app
