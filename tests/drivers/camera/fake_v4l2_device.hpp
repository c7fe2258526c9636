// An in-process fake of a V4L2 capture node, behaving as the kernel's vb2
// framework does for the ioctls the V4L2 backend uses, so the real backend
// (not a copy of it) can be run here, where there is no /dev/video*.
//
// The descriptor it hands out is a real eventfd (pollable, closable) whose
// counter is the number of filled buffers waiting for DQBUF; buffer memory
// is a real memfd that the backend mmap()s and munmap()s itself.
#pragma once

#include <linux/videodev2.h>
#include <sys/time.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "camera/v4l2_io.hpp"

namespace emask::drivers::testing {

class FakeV4l2Device final : public camera_internal::V4l2Io {
public:
    static constexpr const char* kPath = "/dev/fake-video0";

    struct Options {
        bool multiplanar = false;
        std::vector<std::uint32_t> formats{V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV};
        std::uint32_t width_px = 64;
        std::uint32_t height_px = 48;
        std::uint32_t max_width_px = 640;
        std::uint32_t max_height_px = 480;
        std::uint32_t stride_padding_bytes = 16;  // bytesperline = width * bpp + padding
        bool has_exposure = true;                 // EXPOSURE_ABSOLUTE 1..10000 + EXPOSURE_AUTO
        bool has_gain = true;                     // V4L2_CID_GAIN 0..255 (no ANALOGUE_GAIN)
        bool has_crop = true;                     // bounds 0,0/640x480
        bool has_timeperframe = true;
        std::vector<std::uint32_t> intervals_us{33333, 16667};  // discrete, as 1/30 and 1/60 s
        std::uint32_t granted_buffers = 0;                      // 0: as asked (clamped to 2..8)
        std::uint32_t timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
        std::uint32_t capabilities = 0;  // 0: capture (single or multi as above) + streaming
        bool supports_querycap = true;   // false: behaves like /dev/null (ENOTTY)
    };

    explicit FakeV4l2Device(Options options);
    FakeV4l2Device() : FakeV4l2Device(Options{}) {}
    ~FakeV4l2Device() override;

    // V4l2Io
    int open(const char* path, int flags) override;
    int ioctl(int fd, unsigned long request, void* arg) override;
    void* mmap(std::size_t length, int fd, off_t offset) override;

    // The "sensor": fills the oldest queued buffer (every byte of row y is
    // (fill + y) & 0xff) and makes it ready for DQBUF. False when streaming
    // is off or no buffer is queued (the frame is then lost, as on hardware).
    bool complete(std::uint32_t sequence, std::uint8_t fill = 0, bool error = false,
                  std::uint32_t bytesused = 0, timeval timestamp = {100, 500000});

    // Observations for the tests.
    bool streaming() const { return streaming_; }
    std::size_t buffer_count() const { return buffers_.size(); }
    std::size_t queued_count() const { return queued_.size(); }
    int qbuf_calls() const { return qbuf_calls_; }
    int reqbufs_zero_calls() const { return reqbufs_zero_calls_; }
    std::int32_t control(std::uint32_t id) const;
    v4l2_rect crop() const { return crop_; }
    v4l2_fract timeperframe() const { return timeperframe_; }
    std::uint32_t current_fourcc() const { return fourcc_; }

private:
    struct Buffer {
        std::size_t offset = 0;  // in the memfd; page-aligned
        std::array<std::size_t, 3> plane_offset{};
        std::array<std::size_t, 3> plane_length{};
        std::uint32_t planes = 1;
        enum class State { kDequeued, kQueued, kDone } state = State::kDequeued;
        v4l2_buffer done{};
        std::array<v4l2_plane, 3> done_planes{};
    };

    int fail(int err);
    void fill_format(v4l2_format& f, std::uint32_t fourcc, std::uint32_t w, std::uint32_t h) const;
    std::uint32_t memory_planes(std::uint32_t fourcc) const;
    std::uint32_t buf_type() const;
    int do_reqbufs(v4l2_requestbuffers& r);
    int do_querybuf(v4l2_buffer& b);
    int do_qbuf(v4l2_buffer& b);
    int do_dqbuf(v4l2_buffer& b);
    void free_buffers();

    Options o_;
    int event_fd_ = -1;
    int memfd_ = -1;
    std::uint8_t* memory_ = nullptr;
    std::size_t memory_size_ = 0;
    std::uint32_t fourcc_ = 0;
    std::uint32_t width_ = 0;
    std::uint32_t height_ = 0;
    v4l2_rect crop_{0, 0, 640, 480};
    v4l2_fract timeperframe_{1, 30};
    std::map<std::uint32_t, std::int32_t> controls_;
    std::vector<Buffer> buffers_;
    std::deque<std::uint32_t> queued_;
    std::deque<std::uint32_t> done_;
    bool streaming_ = false;
    int qbuf_calls_ = 0;
    int reqbufs_zero_calls_ = 0;
};

}  // namespace emask::drivers::testing
