// The three system calls the V4L2 backend makes on a device, behind an
// interface so that tests can run the real backend against an in-process
// fake device (tests/drivers/camera/fake_v4l2_device.*). The fake returns a
// real pollable descriptor and real mappings, so close(), poll() and
// munmap() stay plain system calls.
#pragma once

#include <sys/types.h>

#include <cstddef>

namespace emask::drivers::camera_internal {

class V4l2Io {
public:
    virtual ~V4l2Io() = default;
    // As open(2): a descriptor, or -1 with errno set.
    virtual int open(const char* path, int flags) = 0;
    // As ioctl(2): -1 with errno set on failure. EINTR is retried by the caller.
    virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
    // As mmap(2) with PROT_READ|PROT_WRITE, MAP_SHARED: MAP_FAILED + errno.
    virtual void* mmap(std::size_t length, int fd, off_t offset) = 0;
};

// The real thing.
V4l2Io& system_v4l2_io() noexcept;

}  // namespace emask::drivers::camera_internal
