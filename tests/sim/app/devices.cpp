#include "devices.hpp"

#include "emask/sim/can_bus_port.hpp"
#include "emask/sim/can_hub.hpp"
#include "emask/sim/render.hpp"
#include "emask/sim/virtual_camera.hpp"
#include "emask/sim/virtual_drive.hpp"
#include "emask/sim/virtual_gpio.hpp"
#include "emask/sim/virtual_hid.hpp"
#include "emask/sim/virtual_light.hpp"

namespace emask::sim::app {

struct Devices::Impl {
    // Declared in start order, so they are destroyed in reverse: the camera
    // first (it reads everything else), the bus and lines last.
    std::shared_ptr<VirtualDrive> drive;
    std::unique_ptr<CanHub> can;           // the simulated bus, or
    std::unique_ptr<CanBusPort> can_port;  // the drive on a kernel bus (socketcan:)
    std::unique_ptr<VirtualGpio> gpio;
    std::unique_ptr<VirtualLight> light;
    std::unique_ptr<VirtualHidLink> hid;
    std::unique_ptr<VirtualCamera> camera;
};

namespace {

VirtualLightOptions light_options(const SimConfig& c) {
    VirtualLightOptions o;
    o.tcp_host = c.modbus_tcp_host;
    o.tcp_port = c.modbus_tcp_port;
    o.rtu_link_path = c.modbus_rtu_link;
    o.rtu_path_file = c.rtu_path_file;
    o.baud = static_cast<int>(c.modbus_baud);
    o.slave_id = c.modbus_slave_id;
    return o;
}

VirtualCameraOptions camera_options(const SimConfig& c) {
    VirtualCameraOptions o;
    o.socket_path = c.camera_path;
    o.truth_dir = c.truth_dir;
    o.scene = c.scene == "scan"       ? SceneChoice::kScan
              : c.scene == "tracking" ? SceneChoice::kTracking
                                      : SceneChoice::kAuto;
    o.sensor.max_width_px = c.sensor_width_px;
    o.sensor.max_height_px = c.sensor_height_px;
    // The optics follow the board's calibration, so that what the firmware
    // believes about the camera is true in the world.
    o.sensor.focal_px = c.px_per_mm * c.camera_distance_mm;
    o.sensor.distance_mm = c.camera_distance_mm;
    const SubjectOptions subject{c.subject_dir, c.performance};
    o.make_renderer = [subject](const CameraModel& model) { return make_renderer(model, subject); };
    return o;
}

template <typename T>
drivers::Status take(drivers::Expected<T> started, T& slot, const char* what) {
    if (!started)
        return drivers::Status(started.status().code(),
                               std::string(what) + ": " + started.status().message());
    slot = std::move(*started);
    return drivers::Status::ok();
}

}  // namespace

drivers::Expected<std::unique_ptr<Devices>> Devices::start(World& world, const SimConfig& config) {
    auto impl = std::make_unique<Impl>();

    VirtualDriveOptions drive_options;
    drive_options.node_id = config.drive_node;
    drive_options.counts_per_turn = config.counts_per_turn;
    // The simulated board's home switch sits where the subject faces the
    // camera, so that a homed table at 0 deg shows the face.
    drive_options.home_switch_start_deg = 0.0;
    auto drive = VirtualDrive::create(world, drive_options);
    if (!drive) return drivers::Status(drive.status().code(), "turntable drive: " + drive.status().message());
    impl->drive = std::shared_ptr<VirtualDrive>(std::move(*drive));

    if (!config.can_kernel_url.empty()) {
        CanBusPortOptions port_options;
        port_options.url = config.can_kernel_url;
        if (auto s = take(CanBusPort::start(port_options, {impl->drive}), impl->can_port, "CAN bus"); !s)
            return s;
    } else {
        CanHubOptions can_options;
        can_options.path = config.can_path;
        can_options.log_path = config.can_log;
        if (auto s = take(CanHub::start(world, can_options, {impl->drive}), impl->can, "CAN bus"); !s)
            return s;
    }

    VirtualGpioOptions gpio_options;
    gpio_options.socket_path = config.gpio_path;
    if (auto s = take(VirtualGpio::start(world, gpio_options), impl->gpio, "GPIO"); !s) return s;

    if (auto s = take(VirtualLight::start(world, light_options(config)), impl->light, "light controller"); !s)
        return s;

    // With hidg: the USB link is the kernel's gadget and host stacks.
    if (config.hid_kernel_url.empty()) {
        VirtualHidLinkOptions hid_options;
        hid_options.socket_path = config.hid_path;
        hid_options.interval_us = config.hid_speed == "full" ? 1000 : 125;
        if (auto s = take(VirtualHidLink::start(world, hid_options), impl->hid, "USB-HID link"); !s) return s;
    }

    // With v4l2: the camera is the kernel's (vivid), not the rendered world.
    if (config.camera_kernel_url.empty()) {
        if (auto s = take(VirtualCamera::start(world, camera_options(config)), impl->camera, "camera"); !s)
            return s;
    }

    return std::unique_ptr<Devices>(new Devices(std::move(impl)));
}

Devices::Devices(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Devices::~Devices() = default;

std::vector<std::pair<std::string, std::string>> Devices::endpoints() const {
    std::vector<std::pair<std::string, std::string>> out;
    const auto add = [&](const auto& device) {
        if (!device) return;
        for (auto& [key, value] : device->endpoints()) {
            std::string k = key;
            for (char& ch : k)
                if (ch == '-' || ch == '.') ch = '_';  // JSON keys as documented: modbus_tcp, camera_truth
            out.emplace_back(k, value);
        }
    };
    add(impl_->can);
    add(impl_->can_port);
    add(impl_->gpio);
    add(impl_->light);
    add(impl_->hid);
    add(impl_->camera);
    return out;
}

}  // namespace emask::sim::app
