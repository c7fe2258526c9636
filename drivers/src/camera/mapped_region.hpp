// RAII owner of one mmap()ed region: every buffer mapping the camera
// backends make is held by one, so no error path can leak it.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <utility>

namespace emask::drivers::camera_internal {

class MappedRegion {
public:
    MappedRegion() = default;
    // Takes ownership of a successful mmap() result.
    MappedRegion(void* address, std::size_t length) noexcept : address_(address), length_(length) {}
    ~MappedRegion() { reset(); }
    MappedRegion(const MappedRegion&) = delete;
    MappedRegion& operator=(const MappedRegion&) = delete;
    MappedRegion(MappedRegion&& other) noexcept
        : address_(std::exchange(other.address_, nullptr)), length_(std::exchange(other.length_, 0)) {}
    MappedRegion& operator=(MappedRegion&& other) noexcept {
        if (this != &other) {
            reset();
            address_ = std::exchange(other.address_, nullptr);
            length_ = std::exchange(other.length_, 0);
        }
        return *this;
    }

    const std::uint8_t* data() const noexcept { return static_cast<const std::uint8_t*>(address_); }
    std::size_t size() const noexcept { return length_; }
    bool valid() const noexcept { return address_ != nullptr; }
    void reset() noexcept {
        if (address_ != nullptr) ::munmap(address_, length_);
        address_ = nullptr;
        length_ = 0;
    }

private:
    void* address_ = nullptr;
    std::size_t length_ = 0;
};

}  // namespace emask::drivers::camera_internal
