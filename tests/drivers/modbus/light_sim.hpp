// A light controller for tests: a ModbusTestServer laid out from the
// protocol register map, refusing requests exactly as the map says (via
// emask_protocol_modbus check_read / apply_write / exception_for), with the
// initial settings and status of a freshly booted controller.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "emask/protocol/modbus/light_state.hpp"
#include "emask/protocol/modbus/register_map.hpp"
#include "modbus_test_server.hpp"

namespace emask::drivers::testing {

class LightSim {
public:
    static std::unique_ptr<LightSim> tcp(
        std::uint16_t port = 0, const protocol::modbus::RegisterMap& map = protocol::modbus::default_map());
    static std::unique_ptr<LightSim> rtu(
        const protocol::modbus::RegisterMap& map = protocol::modbus::default_map());

    ModbusTestServer& server() noexcept { return *server_; }
    std::string url() const { return server_->url(); }
    const protocol::modbus::RegisterMap& map() const noexcept { return map_; }

    // The settings as the controller holds them (coils + holding registers).
    protocol::modbus::ControllerSettings settings() const;
    // Publishes a status (input registers): temperatures, faults, device id.
    void set_status(const protocol::modbus::ControllerStatus& status);
    // Times of the watchdog feed writes the server executed, oldest first.
    std::vector<MonotonicUs> feed_times() const;
    std::vector<std::uint16_t> feed_values() const;
    // Stops answering entirely (a dead or unpowered controller).
    void set_silent(bool silent) { server_->set_silent(silent); }

private:
    LightSim(std::unique_ptr<ModbusTestServer> server, const protocol::modbus::RegisterMap& map);
    static ServerLayout layout_for(const protocol::modbus::RegisterMap& map);
    void install();

    std::unique_ptr<ModbusTestServer> server_;
    protocol::modbus::RegisterMap map_;
};

}  // namespace emask::drivers::testing
