// Scheme -> backend: the one place that knows which camera backends exist.
// A new backend is one more row in kBackends.
#include <array>
#include <string>

#include "camera/libcamera_camera.hpp"
#include "camera/simcam_camera.hpp"
#include "camera/v4l2_camera.hpp"
#include "emask/drivers/camera.hpp"

namespace emask::drivers {
namespace {

struct CameraBackend {
    std::string_view scheme;
    std::string_view example;
    Expected<std::unique_ptr<Camera>> (*open)(const DeviceUrl& url, std::string_view config_key);
    Expected<std::vector<CameraInfo>> (*list)(std::string_view device);
};

Expected<std::unique_ptr<Camera>> open_v4l2(const DeviceUrl& url, std::string_view key) {
    return camera_internal::open_v4l2_camera(url, key);
}
Expected<std::vector<CameraInfo>> list_v4l2(std::string_view device) {
    return camera_internal::list_v4l2_cameras(device);
}

constexpr std::array kBackends{
    CameraBackend{"v4l2", "v4l2:/dev/video0", open_v4l2, list_v4l2},
    CameraBackend{"libcamera", "libcamera:0", camera_internal::open_libcamera_camera,
                  camera_internal::list_libcamera_cameras},
    CameraBackend{"simcam", "simcam:/run/emask-sim/camera.sock", camera_internal::open_simcam_camera,
                  camera_internal::list_simcam_cameras},
};

const CameraBackend* find_backend(std::string_view scheme) {
    for (const CameraBackend& b : kBackends) {
        if (b.scheme == scheme) return &b;
    }
    return nullptr;
}

Status unknown_scheme(std::string_view scheme, std::string_view what) {
    std::string known;
    for (const CameraBackend& b : kBackends)
        known += (known.empty() ? "" : ", ") + std::string(b.scheme) + " (" + std::string(b.example) + ")";
    return Status(StatusCode::kInvalidArgument, std::string(what) + ": unknown camera scheme '" +
                                                    std::string(scheme) + "' (known: " + known + ")");
}

}  // namespace

Expected<std::unique_ptr<Camera>> open_camera(const DeviceUrl& url, std::string_view config_key) {
    const CameraBackend* backend = find_backend(url.scheme);
    if (backend == nullptr)
        return unknown_scheme(url.scheme, config_key.empty() ? std::string_view(url.text) : config_key);
    return backend->open(url, config_key);
}

Expected<std::vector<CameraInfo>> list_cameras(std::string_view scheme, std::string_view device) {
    const CameraBackend* backend = find_backend(scheme);
    if (backend == nullptr) return unknown_scheme(scheme, "camera list");
    return backend->list(device);
}

std::vector<std::string_view> camera_schemes() {
    std::vector<std::string_view> out;
    for (const CameraBackend& b : kBackends) out.push_back(b.scheme);
    return out;
}

}  // namespace emask::drivers
