#include "daemon/core/device_check.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "emask/drivers/camera.hpp"
#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/gpio.hpp"
#include "emask/drivers/hid_endpoint.hpp"
#include "emask/drivers/light_controller.hpp"
#include "emask/drivers/modbus_link.hpp"
#include "emask/drivers/turntable.hpp"

namespace emask::firmware::daemon {

namespace {

struct Probe {
    std::string name;
    drivers::Status status;
    std::string detail;
};

Probe probe_gpio(const BoardConfig& c) {
    auto gpio = drivers::open_gpio(c.gpio.chip, c.gpio.lines, "gpio");
    if (!gpio) return {"gpio", gpio.status(), c.gpio.chip_url};
    std::string detail = (*gpio)->chip().label();
    if (auto estop = (*gpio)->get(drivers::GpioRole::kEstop); estop) {
        detail += *estop ? ", e-stop PRESSED" : ", e-stop released";
    }
    return {"gpio", {}, detail};
}

Probe probe_can(const BoardConfig& c) {
    auto bus = drivers::open_can_bus(c.can.url, "can.bus");
    if (!bus) return {"can", bus.status(), c.can.url};
    auto table = drivers::Turntable::create(**bus, c.can.turntable, "can");
    if (!table) return {"can", table.status(), c.can.url};
    if (drivers::Status s = (*table)->start(); !s) return {"can", s, c.can.url};
    // Bring-up only (probe, configure, start): the drive is not enabled, so
    // nothing moves during a check.
    drivers::Status s = (*table)->run_until(
        [](const drivers::TurntableStatus& st) { return st.phase == drivers::TurntablePhase::kRunning; },
        5'000'000, "drive bring-up");
    if (!s) return {"can", s, c.can.url};
    const drivers::TurntableStatus& st = (*table)->status();
    char detail[160];
    std::snprintf(detail, sizeof detail, "%s: drive node %u running, position %.2f deg", c.can.url.c_str(),
                  static_cast<unsigned>(c.can.turntable.node_id), st.position_wrapped_deg);
    return {"can", {}, detail};
}

Probe probe_camera(const CameraSensorConfig& sensor, const drivers::CameraConfig& wanted, const char* name,
                   const char* key) {
    auto camera = drivers::open_camera(sensor.device, key);
    if (!camera) return {name, camera.status(), sensor.url};
    drivers::CameraConfig config = wanted;
    auto v = (*camera)->validate(config);
    if (!v) return {name, v.status(), sensor.url};
    std::string detail = sensor.url + " " + std::to_string(config.width_px) + "x" +
                         std::to_string(config.height_px) + " " + drivers::to_string(config.format);
    for (const std::string& note : v->notes) detail += "; " + note;
    return {name, {}, detail};
}

Probe probe_light(const BoardConfig& c) {
    auto link = drivers::open_modbus_link(c.modbus.url, "modbus.link", c.modbus.options);
    if (!link) return {"light", link.status(), c.modbus.url};
    drivers::LightControllerOptions options = c.modbus.light;
    options.manage_watchdog = false;  // a check must not change the controller's watchdog
    auto controller = drivers::LightController::start(std::move(link.value()), options);
    if (!controller) return {"light", controller.status(), c.modbus.url};
    auto status = (*controller)->status();
    if (!status) return {"light", status.status(), c.modbus.url};
    char detail[200];
    std::snprintf(detail, sizeof detail, "%s: controller firmware %u.%u, coax %.1f C%s", c.modbus.url.c_str(),
                  static_cast<unsigned>(status->controller.firmware.major),
                  static_cast<unsigned>(status->controller.firmware.minor),
                  status->temperature_c(protocol::modbus::LightChannel::kCoax),
                  status->any_fault_bit() ? ", FAULT BITS SET" : "");
    return {"light", {}, detail};
}

Probe probe_hid(const BoardConfig& c) {
    auto endpoint = drivers::open_hid_device_endpoint(c.usb.url, "usb.hid");
    if (!endpoint) return {"hid", endpoint.status(), c.usb.url};
    return {"hid", {}, c.usb.url + " (" + drivers::to_string((*endpoint)->state()) + ")"};
}

Probe probe_storage(const BoardConfig& c) {
    std::error_code ec;
    const std::filesystem::path root(c.storage.path);
    std::filesystem::path existing = root;
    while (!existing.empty() && !std::filesystem::exists(existing, ec)) existing = existing.parent_path();
    if (existing.empty()) {
        return {"storage",
                {drivers::StatusCode::kNotFound, "storage.path: no existing parent of " + c.storage.path},
                ""};
    }
    const auto space = std::filesystem::space(existing, ec);
    if (ec) return {"storage", drivers::Status::from_errno(ec.value(), "storage.path " + c.storage.path), ""};
    const std::uint64_t free_mb = space.available >> 20;
    if (space.available < c.storage.min_free_bytes) {
        return {
            "storage",
            {drivers::StatusCode::kIo,
             "storage.path " + c.storage.path + ": only " + std::to_string(free_mb) +
                 " MB free, storage.min_free_mb asks for " + std::to_string(c.storage.min_free_bytes >> 20)},
            ""};
    }
    return {"storage", {}, c.storage.path + " (" + std::to_string(free_mb) + " MB free)"};
}

}  // namespace

int check_devices(const BoardConfig& config, std::FILE* out) {
    std::vector<Probe> probes;
    probes.push_back(probe_storage(config));
    probes.push_back(probe_gpio(config));
    probes.push_back(probe_hid(config));
    probes.push_back(probe_can(config));
    probes.push_back(probe_light(config));
    probes.push_back(probe_camera(config.camera.tracking_camera, tracking_camera_config(config), "camera",
                                  "camera.device"));
    if (!config.camera.photo_shares_tracking_camera) {
        probes.push_back(probe_camera(config.camera.photo_camera, scan_camera_config(config), "photo camera",
                                      "camera.photo.device"));
    }
    int failures = 0;
    for (const Probe& p : probes) {
        if (p.status) {
            std::fprintf(out, "ok    %-12s %s\n", p.name.c_str(), p.detail.c_str());
        } else {
            ++failures;
            std::fprintf(out, "FAIL  %-12s %s\n", p.name.c_str(), p.status.message().c_str());
        }
    }
    std::fprintf(out, "%s: %d of %zu devices failed\n", failures == 0 ? "check passed" : "check FAILED",
                 failures, probes.size());
    return failures == 0 ? 0 : 1;
}

}  // namespace emask::firmware::daemon
