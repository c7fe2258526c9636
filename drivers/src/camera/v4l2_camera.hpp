// The V4L2 backend: v4l2:/dev/videoN. MMAP streaming on a single- or
// multi-planar video capture node, exactly in the order the kernel's
// mmap.html describes (QUERYCAP, S_FMT, REQBUFS, QUERYBUF + mmap, QBUF,
// STREAMON, poll + DQBUF/QBUF, STREAMOFF, munmap, REQBUFS(0)).
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include "camera/v4l2_io.hpp"
#include "emask/drivers/camera.hpp"

namespace emask::drivers::camera_internal {

// Opens url.fields[0] (a device path). Errors as open_camera(); a file that
// is not a V4L2 capture node gives kUnsupported "not a V4L2 capture device".
Expected<std::unique_ptr<Camera>> open_v4l2_camera(const DeviceUrl& url, std::string_view config_key,
                                                   V4l2Io& io = system_v4l2_io());

// Capture nodes under /dev (video0, video1, ... in numeric order), or just
// `device`. Nodes that cannot be opened are listed with the reason.
Expected<std::vector<CameraInfo>> list_v4l2_cameras(std::string_view device, V4l2Io& io = system_v4l2_io());

}  // namespace emask::drivers::camera_internal
