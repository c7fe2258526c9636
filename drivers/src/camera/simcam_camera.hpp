// The simulator backend: simcam:PATH. Frames from emask-sim's virtual
// camera over a Unix SOCK_SEQPACKET socket (docs/sim/camera.md): the sensor
// adjusts the configuration like a kernel driver's TRY_FMT, the frame buffers
// are memfd shared memory passed with SCM_RIGHTS and mapped read-only here
// (zero copy, like V4L2 MMAP), and every frame carries its start-of-exposure
// time on CLOCK_MONOTONIC, the exposure and gain it used.
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include "emask/drivers/camera.hpp"

namespace emask::drivers::camera_internal {

// Connects to url.fields[0] (a socket path) and reads the sensor's info.
// Errors: kInvalidArgument (no path), kNotFound (nothing listening there:
// "is emask-sim running?"), kProtocol (not a simcam socket, e.g. a simgpio
// one: the message says which service it is), kTimeout, kBusy (another
// client streams from it).
Expected<std::unique_ptr<Camera>> open_simcam_camera(const DeviceUrl& url, std::string_view config_key);

// The one camera at `device` (a socket path); simcam sockets cannot be
// discovered, so an empty `device` lists nothing.
Expected<std::vector<CameraInfo>> list_simcam_cameras(std::string_view device);

}  // namespace emask::drivers::camera_internal
