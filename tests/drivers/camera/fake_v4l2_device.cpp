#include "fake_v4l2_device.hpp"

#include <sys/eventfd.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace emask::drivers::testing {
namespace {

constexpr std::size_t kPage = 4096;

std::size_t page_align(std::size_t n) { return (n + kPage - 1) / kPage * kPage; }

std::uint32_t bytes_per_pixel(std::uint32_t fourcc) {
    switch (fourcc) {
        case V4L2_PIX_FMT_Y16:
        case V4L2_PIX_FMT_YUYV: return 2;
        case V4L2_PIX_FMT_RGB24:
        case V4L2_PIX_FMT_BGR24: return 3;
        default: return 1;
    }
}

}  // namespace

FakeV4l2Device::FakeV4l2Device(Options options) : o_(std::move(options)) {
    event_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_SEMAPHORE | EFD_CLOEXEC);
    fourcc_ = o_.formats.empty() ? V4L2_PIX_FMT_GREY : o_.formats.front();
    width_ = o_.width_px;
    height_ = o_.height_px;
    crop_ = {0, 0, o_.max_width_px, o_.max_height_px};
    if (o_.has_exposure) {
        controls_[V4L2_CID_EXPOSURE_ABSOLUTE] = 100;
        controls_[V4L2_CID_EXPOSURE_AUTO] = V4L2_EXPOSURE_APERTURE_PRIORITY;
    }
    if (o_.has_gain) controls_[V4L2_CID_GAIN] = 32;
}

FakeV4l2Device::~FakeV4l2Device() {
    free_buffers();
    if (event_fd_ >= 0) ::close(event_fd_);
}

int FakeV4l2Device::fail(int err) {
    errno = err;
    return -1;
}

int FakeV4l2Device::open(const char* path, int /*flags*/) {
    if (std::strcmp(path, kPath) != 0) return fail(ENOENT);
    return ::dup(event_fd_);
}

std::uint32_t FakeV4l2Device::buf_type() const {
    return o_.multiplanar ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;
}

std::uint32_t FakeV4l2Device::memory_planes(std::uint32_t fourcc) const {
    if (!o_.multiplanar) return 1;
    if (fourcc == V4L2_PIX_FMT_NV12M) return 2;
    if (fourcc == V4L2_PIX_FMT_YUV420M) return 3;
    return 1;
}

void FakeV4l2Device::fill_format(v4l2_format& f, std::uint32_t fourcc, std::uint32_t w,
                                 std::uint32_t h) const {
    w = std::clamp<std::uint32_t>(w & ~1U, 16, o_.max_width_px);
    h = std::clamp<std::uint32_t>(h & ~1U, 16, o_.max_height_px);
    const std::uint32_t bpl = w * bytes_per_pixel(fourcc) + o_.stride_padding_bytes;
    std::uint32_t size = bpl * h;
    if (fourcc == V4L2_PIX_FMT_NV12) size += bpl * (h / 2);
    if (fourcc == V4L2_PIX_FMT_YUV420) size += 2 * (bpl / 2) * (h / 2);
    std::memset(&f.fmt, 0, sizeof f.fmt);
    f.type = buf_type();
    if (!o_.multiplanar) {
        f.fmt.pix.width = w;
        f.fmt.pix.height = h;
        f.fmt.pix.pixelformat = fourcc;
        f.fmt.pix.field = V4L2_FIELD_NONE;
        f.fmt.pix.bytesperline = bpl;
        f.fmt.pix.sizeimage = size;
        return;
    }
    f.fmt.pix_mp.width = w;
    f.fmt.pix_mp.height = h;
    f.fmt.pix_mp.pixelformat = fourcc;
    f.fmt.pix_mp.field = V4L2_FIELD_NONE;
    const std::uint32_t planes = memory_planes(fourcc);
    f.fmt.pix_mp.num_planes = static_cast<__u8>(planes);
    if (planes == 1) {
        f.fmt.pix_mp.plane_fmt[0].bytesperline = bpl;
        f.fmt.pix_mp.plane_fmt[0].sizeimage = size;
        return;
    }
    f.fmt.pix_mp.plane_fmt[0] = {bpl * h, bpl, {}};
    if (planes == 2) {
        f.fmt.pix_mp.plane_fmt[1] = {bpl * (h / 2), bpl, {}};
    } else {
        f.fmt.pix_mp.plane_fmt[1] = {(bpl / 2) * (h / 2), bpl / 2, {}};
        f.fmt.pix_mp.plane_fmt[2] = {(bpl / 2) * (h / 2), bpl / 2, {}};
    }
}

std::int32_t FakeV4l2Device::control(std::uint32_t id) const {
    const auto it = controls_.find(id);
    return it == controls_.end() ? -1 : it->second;
}

void FakeV4l2Device::free_buffers() {
    if (memory_ != nullptr) ::munmap(memory_, memory_size_);
    if (memfd_ >= 0) ::close(memfd_);
    memory_ = nullptr;
    memfd_ = -1;
    memory_size_ = 0;
    buffers_.clear();
    queued_.clear();
    done_.clear();
}

int FakeV4l2Device::do_reqbufs(v4l2_requestbuffers& r) {
    if (r.type != buf_type() || r.memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
    if (streaming_) return fail(EBUSY);
    free_buffers();
    if (r.count == 0) {
        ++reqbufs_zero_calls_;
        return 0;
    }
    r.count = o_.granted_buffers != 0 ? o_.granted_buffers : std::clamp<std::uint32_t>(r.count, 2, 8);
    v4l2_format f{};
    fill_format(f, fourcc_, width_, height_);
    const std::uint32_t planes = memory_planes(fourcc_);
    std::array<std::size_t, 3> lengths{};
    if (o_.multiplanar) {
        for (std::uint32_t p = 0; p < planes; ++p) lengths[p] = f.fmt.pix_mp.plane_fmt[p].sizeimage;
    } else {
        lengths[0] = f.fmt.pix.sizeimage;
    }
    std::size_t per_buffer = 0;
    for (std::uint32_t p = 0; p < planes; ++p) per_buffer += page_align(lengths[p]);
    memory_size_ = per_buffer * r.count;
    memfd_ = ::memfd_create("fake-v4l2", MFD_CLOEXEC);
    if (memfd_ < 0 || ::ftruncate(memfd_, static_cast<off_t>(memory_size_)) < 0) return fail(ENOMEM);
    memory_ = static_cast<std::uint8_t*>(
        ::mmap(nullptr, memory_size_, PROT_READ | PROT_WRITE, MAP_SHARED, memfd_, 0));
    buffers_.resize(r.count);
    for (std::uint32_t i = 0; i < r.count; ++i) {
        Buffer& b = buffers_[i];
        b.offset = per_buffer * i;
        b.planes = planes;
        std::size_t at = b.offset;
        for (std::uint32_t p = 0; p < planes; ++p) {
            b.plane_offset[p] = at;
            b.plane_length[p] = lengths[p];
            at += page_align(lengths[p]);
        }
    }
    return 0;
}

int FakeV4l2Device::do_querybuf(v4l2_buffer& b) {
    if (b.type != buf_type() || b.index >= buffers_.size()) return fail(EINVAL);
    const Buffer& buf = buffers_[b.index];
    b.memory = V4L2_MEMORY_MMAP;
    if (!o_.multiplanar) {
        b.length = static_cast<__u32>(buf.plane_length[0]);
        b.m.offset = static_cast<__u32>(buf.plane_offset[0]);
        return 0;
    }
    if (b.length < buf.planes || b.m.planes == nullptr) return fail(EINVAL);
    b.length = buf.planes;
    for (std::uint32_t p = 0; p < buf.planes; ++p) {
        b.m.planes[p].length = static_cast<__u32>(buf.plane_length[p]);
        b.m.planes[p].m.mem_offset = static_cast<__u32>(buf.plane_offset[p]);
    }
    return 0;
}

int FakeV4l2Device::do_qbuf(v4l2_buffer& b) {
    ++qbuf_calls_;
    if (b.type != buf_type() || b.memory != V4L2_MEMORY_MMAP || b.index >= buffers_.size())
        return fail(EINVAL);
    Buffer& buf = buffers_[b.index];
    if (buf.state != Buffer::State::kDequeued) return fail(EINVAL);
    if (o_.multiplanar && (b.m.planes == nullptr || b.length < buf.planes)) return fail(EINVAL);
    buf.state = Buffer::State::kQueued;
    queued_.push_back(b.index);
    return 0;
}

int FakeV4l2Device::do_dqbuf(v4l2_buffer& b) {
    if (b.type != buf_type() || b.memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
    if (done_.empty()) return fail(EAGAIN);
    const std::uint32_t index = done_.front();
    Buffer& buf = buffers_[index];
    if (o_.multiplanar && (b.m.planes == nullptr || b.length < buf.planes)) return fail(EINVAL);
    done_.pop_front();
    std::uint64_t one = 0;
    (void)!::read(event_fd_, &one, sizeof one);
    v4l2_plane* user_planes = b.m.planes;
    b = buf.done;
    if (o_.multiplanar) {
        b.m.planes = user_planes;
        b.length = buf.planes;
        for (std::uint32_t p = 0; p < buf.planes; ++p) user_planes[p] = buf.done_planes[p];
    }
    buf.state = Buffer::State::kDequeued;
    return 0;
}

bool FakeV4l2Device::complete(std::uint32_t sequence, std::uint8_t fill, bool error, std::uint32_t bytesused,
                              timeval timestamp) {
    if (!streaming_ || queued_.empty()) return false;
    const std::uint32_t index = queued_.front();
    queued_.pop_front();
    Buffer& buf = buffers_[index];
    v4l2_format f{};
    fill_format(f, fourcc_, width_, height_);
    const std::uint32_t bpl =
        o_.multiplanar ? f.fmt.pix_mp.plane_fmt[0].bytesperline : f.fmt.pix.bytesperline;
    for (std::uint32_t p = 0; p < buf.planes; ++p) {
        std::uint8_t* base = memory_ + buf.plane_offset[p];
        for (std::size_t i = 0; i < buf.plane_length[p]; ++i)
            base[i] = p == 0 ? static_cast<std::uint8_t>(fill + i / bpl) : fill;
    }
    buf.done = {};
    buf.done.index = index;
    buf.done.type = buf_type();
    buf.done.memory = V4L2_MEMORY_MMAP;
    buf.done.flags = o_.timestamp_flags | (error ? V4L2_BUF_FLAG_ERROR : 0U);
    buf.done.field = V4L2_FIELD_NONE;
    buf.done.sequence = sequence;
    buf.done.timestamp = timestamp;
    if (!o_.multiplanar) {
        buf.done.bytesused = bytesused != 0 ? bytesused : static_cast<__u32>(buf.plane_length[0]);
        buf.done.length = static_cast<__u32>(buf.plane_length[0]);
        buf.done.m.offset = static_cast<__u32>(buf.plane_offset[0]);
    } else {
        for (std::uint32_t p = 0; p < buf.planes; ++p) {
            buf.done_planes[p] = {};
            buf.done_planes[p].bytesused =
                bytesused != 0 && p == 0 ? bytesused : static_cast<__u32>(buf.plane_length[p]);
            buf.done_planes[p].length = static_cast<__u32>(buf.plane_length[p]);
            buf.done_planes[p].m.mem_offset = static_cast<__u32>(buf.plane_offset[p]);
        }
    }
    buf.state = Buffer::State::kDone;
    done_.push_back(index);
    const std::uint64_t one = 1;
    (void)!::write(event_fd_, &one, sizeof one);
    return true;
}

void* FakeV4l2Device::mmap(std::size_t length, int /*fd*/, off_t offset) {
    for (const Buffer& b : buffers_) {
        for (std::uint32_t p = 0; p < b.planes; ++p) {
            if (static_cast<std::size_t>(offset) == b.plane_offset[p] && length <= b.plane_length[p])
                return ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, memfd_, offset);
        }
    }
    errno = EINVAL;
    return MAP_FAILED;
}

int FakeV4l2Device::ioctl(int /*fd*/, unsigned long request, void* arg) {
    switch (request) {
        case VIDIOC_QUERYCAP: {
            if (!o_.supports_querycap) return fail(ENOTTY);
            auto& cap = *static_cast<v4l2_capability*>(arg);
            cap = {};
            std::strncpy(reinterpret_cast<char*>(cap.driver), "fake", sizeof cap.driver - 1);
            std::strncpy(reinterpret_cast<char*>(cap.card), "Fake camera", sizeof cap.card - 1);
            std::strncpy(reinterpret_cast<char*>(cap.bus_info), "platform:fake", sizeof cap.bus_info - 1);
            const std::uint32_t caps =
                o_.capabilities != 0
                    ? o_.capabilities
                    : ((o_.multiplanar ? V4L2_CAP_VIDEO_CAPTURE_MPLANE : V4L2_CAP_VIDEO_CAPTURE) |
                       V4L2_CAP_STREAMING);
            cap.device_caps = caps;
            cap.capabilities = caps | V4L2_CAP_DEVICE_CAPS;
            return 0;
        }
        case VIDIOC_ENUM_FMT: {
            auto& d = *static_cast<v4l2_fmtdesc*>(arg);
            if (d.type != buf_type() || d.index >= o_.formats.size()) return fail(EINVAL);
            d.pixelformat = o_.formats[d.index];
            return 0;
        }
        case VIDIOC_G_FMT: {
            auto& f = *static_cast<v4l2_format*>(arg);
            if (f.type != buf_type()) return fail(EINVAL);
            fill_format(f, fourcc_, width_, height_);
            return 0;
        }
        case VIDIOC_TRY_FMT:
        case VIDIOC_S_FMT: {
            auto& f = *static_cast<v4l2_format*>(arg);
            if (f.type != buf_type()) return fail(EINVAL);
            if (request == VIDIOC_S_FMT && !buffers_.empty()) return fail(EBUSY);
            std::uint32_t fourcc = o_.multiplanar ? f.fmt.pix_mp.pixelformat : f.fmt.pix.pixelformat;
            const std::uint32_t w = o_.multiplanar ? f.fmt.pix_mp.width : f.fmt.pix.width;
            const std::uint32_t h = o_.multiplanar ? f.fmt.pix_mp.height : f.fmt.pix.height;
            if (std::find(o_.formats.begin(), o_.formats.end(), fourcc) == o_.formats.end())
                fourcc = o_.formats.front();  // drivers substitute, they do not refuse
            fill_format(f, fourcc, w, h);
            if (request == VIDIOC_S_FMT) {
                fourcc_ = fourcc;
                width_ = o_.multiplanar ? f.fmt.pix_mp.width : f.fmt.pix.width;
                height_ = o_.multiplanar ? f.fmt.pix_mp.height : f.fmt.pix.height;
            }
            return 0;
        }
        case VIDIOC_G_PARM:
        case VIDIOC_S_PARM: {
            auto& p = *static_cast<v4l2_streamparm*>(arg);
            if (p.type != buf_type()) return fail(EINVAL);
            if (!o_.has_timeperframe && request == VIDIOC_S_PARM) return fail(ENOTTY);
            if (request == VIDIOC_S_PARM && !o_.intervals_us.empty()) {
                const v4l2_fract want = p.parm.capture.timeperframe;
                const double want_us = want.denominator != 0 ? 1e6 * want.numerator / want.denominator : 0;
                std::uint32_t best = o_.intervals_us.front();
                for (std::uint32_t us : o_.intervals_us) {
                    if (std::abs(us - want_us) < std::abs(best - want_us)) best = us;
                }
                timeperframe_ = {best, 1'000'000};
            }
            std::memset(&p.parm, 0, sizeof p.parm);
            p.parm.capture.capability = o_.has_timeperframe ? V4L2_CAP_TIMEPERFRAME : 0U;
            p.parm.capture.timeperframe = timeperframe_;
            return 0;
        }
        case VIDIOC_ENUM_FRAMEINTERVALS: {
            auto& e = *static_cast<v4l2_frmivalenum*>(arg);
            if (!o_.has_timeperframe || e.index >= o_.intervals_us.size()) return fail(EINVAL);
            e.type = V4L2_FRMIVAL_TYPE_DISCRETE;
            e.discrete = {o_.intervals_us[e.index], 1'000'000};
            return 0;
        }
        case VIDIOC_QUERYCTRL: {
            auto& q = *static_cast<v4l2_queryctrl*>(arg);
            const std::uint32_t id = q.id;
            q = {};
            q.id = id;
            if (o_.has_exposure && id == V4L2_CID_EXPOSURE_ABSOLUTE) {
                q.type = V4L2_CTRL_TYPE_INTEGER;
                std::strncpy(reinterpret_cast<char*>(q.name), "Exposure Time, Absolute", sizeof q.name - 1);
                q.minimum = 1;
                q.maximum = 10000;
                q.step = 1;
                q.default_value = 100;
                return 0;
            }
            if (o_.has_exposure && id == V4L2_CID_EXPOSURE_AUTO) {
                q.type = V4L2_CTRL_TYPE_MENU;
                std::strncpy(reinterpret_cast<char*>(q.name), "Auto Exposure", sizeof q.name - 1);
                q.minimum = 0;
                q.maximum = 3;
                q.step = 1;
                q.default_value = V4L2_EXPOSURE_APERTURE_PRIORITY;
                return 0;
            }
            if (o_.has_gain && id == V4L2_CID_GAIN) {
                q.type = V4L2_CTRL_TYPE_INTEGER;
                std::strncpy(reinterpret_cast<char*>(q.name), "Gain", sizeof q.name - 1);
                q.minimum = 0;
                q.maximum = 255;
                q.step = 1;
                q.default_value = 32;
                return 0;
            }
            return fail(EINVAL);
        }
        case VIDIOC_G_CTRL:
        case VIDIOC_S_CTRL: {
            auto& c = *static_cast<v4l2_control*>(arg);
            auto it = controls_.find(c.id);
            if (it == controls_.end()) return fail(EINVAL);
            if (request == VIDIOC_G_CTRL) {
                c.value = it->second;
                return 0;
            }
            if (c.id == V4L2_CID_EXPOSURE_ABSOLUTE) c.value = std::clamp(c.value, 1, 10000);
            if (c.id == V4L2_CID_GAIN) c.value = std::clamp(c.value, 0, 255);
            it->second = c.value;
            return 0;
        }
        case VIDIOC_G_SELECTION:
        case VIDIOC_S_SELECTION: {
            if (!o_.has_crop) return fail(ENOTTY);
            auto& s = *static_cast<v4l2_selection*>(arg);
            if (s.type != V4L2_BUF_TYPE_VIDEO_CAPTURE && s.type != V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE)
                return fail(EINVAL);
            const v4l2_rect bounds{0, 0, o_.max_width_px, o_.max_height_px};
            if (request == VIDIOC_G_SELECTION) {
                if (s.target == V4L2_SEL_TGT_CROP_BOUNDS || s.target == V4L2_SEL_TGT_CROP_DEFAULT) {
                    s.r = bounds;
                } else if (s.target == V4L2_SEL_TGT_CROP) {
                    s.r = crop_;
                } else {
                    return fail(EINVAL);
                }
                return 0;
            }
            if (s.target != V4L2_SEL_TGT_CROP) return fail(EINVAL);
            if (streaming_) return fail(EBUSY);
            v4l2_rect r = s.r;
            r.width = std::clamp<std::uint32_t>(r.width & ~1U, 16, bounds.width);
            r.height = std::clamp<std::uint32_t>(r.height & ~1U, 16, bounds.height);
            r.left = std::clamp<std::int32_t>(r.left, 0, static_cast<std::int32_t>(bounds.width - r.width));
            r.top = std::clamp<std::int32_t>(r.top, 0, static_cast<std::int32_t>(bounds.height - r.height));
            crop_ = r;
            s.r = r;
            return 0;
        }
        case VIDIOC_REQBUFS: return do_reqbufs(*static_cast<v4l2_requestbuffers*>(arg));
        case VIDIOC_QUERYBUF: return do_querybuf(*static_cast<v4l2_buffer*>(arg));
        case VIDIOC_QBUF: return do_qbuf(*static_cast<v4l2_buffer*>(arg));
        case VIDIOC_DQBUF: return do_dqbuf(*static_cast<v4l2_buffer*>(arg));
        case VIDIOC_STREAMON: {
            if (*static_cast<std::uint32_t*>(arg) != buf_type() || buffers_.empty()) return fail(EINVAL);
            streaming_ = true;
            return 0;
        }
        case VIDIOC_STREAMOFF: {
            if (*static_cast<std::uint32_t*>(arg) != buf_type()) return fail(EINVAL);
            streaming_ = false;
            for (Buffer& b : buffers_) b.state = Buffer::State::kDequeued;
            queued_.clear();
            done_.clear();
            std::uint64_t drain = 0;
            while (::read(event_fd_, &drain, sizeof drain) > 0) {
            }
            return 0;
        }
        default: return fail(ENOTTY);
    }
}

}  // namespace emask::drivers::testing
