#include "camera/v4l2_io.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>

namespace emask::drivers::camera_internal {
namespace {

class SystemV4l2Io final : public V4l2Io {
public:
    int open(const char* path, int flags) override { return ::open(path, flags); }
    int ioctl(int fd, unsigned long request, void* arg) override { return ::ioctl(fd, request, arg); }
    void* mmap(std::size_t length, int fd, off_t offset) override {
        return ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset);
    }
};

}  // namespace

V4l2Io& system_v4l2_io() noexcept {
    static SystemV4l2Io io;
    return io;
}

}  // namespace emask::drivers::camera_internal
