#include "light_sim.hpp"

#include <algorithm>
#include <stdexcept>

#include "emask/protocol/modbus/requests.hpp"

namespace emask::drivers::testing {

namespace pm = protocol::modbus;

LightSim::LightSim(std::unique_ptr<ModbusTestServer> server, const pm::RegisterMap& map)
    : server_(std::move(server)), map_(map) {}

std::unique_ptr<LightSim> LightSim::tcp(std::uint16_t port, const pm::RegisterMap& map) {
    std::unique_ptr<LightSim> sim(new LightSim(ModbusTestServer::tcp(layout_for(map), port), map));
    sim->install();
    return sim;
}

std::unique_ptr<LightSim> LightSim::rtu(const pm::RegisterMap& map) {
    std::unique_ptr<LightSim> sim(new LightSim(ModbusTestServer::rtu_pty(layout_for(map)), map));
    sim->install();
    return sim;
}

// One contiguous block per table, from the lowest to the highest field.
ServerLayout LightSim::layout_for(const pm::RegisterMap& map) {
    if (!pm::validate(map)) throw std::runtime_error("LightSim: invalid register map");
    ServerLayout layout;
    auto grow = [](AddressBlock& block, bool& seen, std::uint32_t address, std::uint32_t width) {
        const std::uint32_t start = seen ? std::min<std::uint32_t>(block.start, address) : address;
        const std::uint32_t end =
            seen ? std::max<std::uint32_t>(block.start + block.count, address + width) : address + width;
        block.start = static_cast<std::uint16_t>(start);
        block.count = static_cast<std::uint16_t>(end - start);
        seen = true;
    };
    bool coils = false, holding = false, input = false;
    for (const pm::RegisterField& f : pm::register_fields(map)) {
        switch (f.table) {
            case pm::ModbusTable::kCoil: grow(layout.coils, coils, f.address, f.width); break;
            case pm::ModbusTable::kHoldingRegister: grow(layout.holding, holding, f.address, f.width); break;
            case pm::ModbusTable::kInputRegister: grow(layout.input, input, f.address, f.width); break;
            case pm::ModbusTable::kDiscreteInput: break;
        }
    }
    layout.slave_id = 1;
    return layout;
}

void LightSim::install() {
    auto settings = pm::encode_settings(map_, pm::ControllerSettings{});
    if (!settings) throw std::runtime_error("LightSim: encode_settings");
    for (const pm::RegisterValue& v : *settings) {
        if (v.table == pm::ModbusTable::kCoil) {
            server_->set_coil(v.address, v.value != 0);
        } else {
            server_->set_holding(v.address, v.value);
        }
    }
    set_status(pm::ControllerStatus{});

    // Refuse what the map refuses, with the exception the map names.
    server_->set_validator([map = map_](const ServerRequest& req) -> std::uint8_t {
        const auto fc = static_cast<pm::ModbusFunction>(req.function);
        if (req.is_write()) {
            auto applied = pm::apply_write(map, pm::ControllerSettings{}, fc, req.address, req.values);
            return applied ? 0 : static_cast<std::uint8_t>(pm::exception_for(applied.error()));
        }
        auto read = pm::check_read(map, fc, req.address, req.count);
        return read ? 0 : static_cast<std::uint8_t>(pm::exception_for(read.error()));
    });
}

pm::ControllerSettings LightSim::settings() const {
    const ServerLayout layout = layout_for(map_);
    std::vector<std::uint16_t> coils(layout.coils.count), holding(layout.holding.count);
    for (std::uint16_t i = 0; i < layout.coils.count; ++i)
        coils[i] = server_->coil(layout.coils.start + i) ? 1 : 0;
    for (std::uint16_t i = 0; i < layout.holding.count; ++i)
        holding[i] = server_->holding(layout.holding.start + i);
    const std::array<pm::RegisterBlock, 2> blocks = {
        pm::RegisterBlock{pm::ModbusTable::kCoil, layout.coils.start, coils},
        pm::RegisterBlock{pm::ModbusTable::kHoldingRegister, layout.holding.start, holding}};
    auto decoded = pm::decode_settings(map_, blocks);
    if (!decoded) throw std::runtime_error("LightSim: settings do not decode: " + decoded.error().message());
    return *decoded;
}

void LightSim::set_status(const pm::ControllerStatus& status) {
    auto values = pm::encode_status(map_, status);
    if (!values) throw std::runtime_error("LightSim: encode_status: " + values.error().message());
    for (const pm::RegisterValue& v : *values) server_->set_input(v.address, v.value);
}

std::vector<MonotonicUs> LightSim::feed_times() const {
    std::vector<MonotonicUs> times;
    for (const ServerRequest& w : server_->writes()) {
        if (w.function != 5 && w.function != 15 && w.address <= map_.watchdog_feed &&
            map_.watchdog_feed < static_cast<std::uint32_t>(w.address) + w.count) {
            times.push_back(w.at_us);
        }
    }
    return times;
}

std::vector<std::uint16_t> LightSim::feed_values() const {
    std::vector<std::uint16_t> values;
    for (const ServerRequest& w : server_->writes()) {
        if (w.function != 5 && w.function != 15 && w.address <= map_.watchdog_feed &&
            map_.watchdog_feed < static_cast<std::uint32_t>(w.address) + w.count) {
            values.push_back(w.values.at(map_.watchdog_feed - w.address));
        }
    }
    return values;
}

}  // namespace emask::drivers::testing
