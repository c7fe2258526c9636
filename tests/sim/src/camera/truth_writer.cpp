#include "truth_writer.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstring>
#include <numbers>

namespace emask::sim::camera_internal {
namespace {

void copy_record(TruthRecord& to, const TruthRecord& from, const std::vector<DotTruth>& dots,
                 std::size_t max_dots) noexcept {
    std::vector<DotTruth> keep = std::move(to.dots);  // keeps its reserved capacity
    to = TruthRecord{};
    to.sequence = from.sequence;
    to.fate = from.fate;
    to.buffer = from.buffer;
    to.start_us = from.start_us;
    to.mid_exposure_us = from.mid_exposure_us;
    to.reported_start_us = from.reported_start_us;
    to.reported_mid_exposure_us = from.reported_mid_exposure_us;
    to.ready_us = from.ready_us;
    to.sent_us = from.sent_us;
    to.exposure_us = from.exposure_us;
    to.gain_milli = from.gain_milli;
    to.angle_rad = from.angle_rad;
    to.scene = from.scene;
    to.coax_light = from.coax_light;
    to.photo_light = from.photo_light;
    to.line_light = from.line_light;
    to.performance_time_s = from.performance_time_s;
    to.dots_total = static_cast<std::uint32_t>(dots.size());
    const std::size_t n = std::min(dots.size(), max_dots);
    keep.assign(dots.begin(),
                dots.begin() + static_cast<std::ptrdiff_t>(n));  // within capacity: no allocation
    to.dots = std::move(keep);
}

__attribute__((format(printf, 2, 3))) void append(std::string& out, const char* fmt, ...) {
    char buf[160];
    va_list args;
    va_start(args, fmt);
    const int n = std::vsnprintf(buf, sizeof buf, fmt, args);
    va_end(args);
    if (n > 0) out.append(buf, static_cast<std::size_t>(std::min<int>(n, sizeof buf - 1)));
}

// Scene names as in render.hpp (kept here so the camera does not need the
// renderer's library).
const char* scene_name(SceneKind scene) noexcept { return scene == SceneKind::kScan ? "scan" : "tracking"; }

}  // namespace

const char* to_string(FrameFate fate) noexcept {
    switch (fate) {
        case FrameFate::kDelivered: return "delivered";
        case FrameFate::kDropFault: return "drop-fault";
        case FrameFate::kNoBuffer: return "no-buffer";
        case FrameFate::kLate: return "late";
    }
    return "unknown";
}

drivers::Expected<std::unique_ptr<TruthWriter>> TruthWriter::open(const std::string& path,
                                                                  std::size_t queue_frames,
                                                                  std::size_t max_dots) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (f == nullptr)
        return drivers::Status(drivers::StatusCode::kIo,
                               "camera truth file " + path + ": " + std::strerror(errno));
    std::setvbuf(f, nullptr, _IOFBF, 1 << 16);
    return std::unique_ptr<TruthWriter>(
        new TruthWriter(path, f, std::max<std::size_t>(queue_frames, 1), max_dots));
}

TruthWriter::TruthWriter(std::string path, std::FILE* file, std::size_t queue_frames, std::size_t max_dots)
    : path_(std::move(path)), file_(file), max_dots_(max_dots), ring_(queue_frames) {
    for (TruthRecord& r : ring_) r.dots.reserve(max_dots_);
    line_.reserve(256 + 96 * max_dots_);
    thread_ = std::thread([this] { run(); });
}

TruthWriter::~TruthWriter() {
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
    std::fclose(file_);
}

bool TruthWriter::push(const TruthRecord& record, const std::vector<DotTruth>& dots) noexcept {
    {
        std::lock_guard lock(mutex_);
        if (count_ == ring_.size()) {
            ++overflows_;
            return false;
        }
        copy_record(ring_[(head_ + count_) % ring_.size()], record, dots, max_dots_);
        ++count_;
    }
    wake_.notify_one();
    return true;
}

bool TruthWriter::flush(int timeout_ms) {
    std::unique_lock lock(mutex_);
    return idle_.wait_for(lock, std::chrono::milliseconds(timeout_ms),
                          [this] { return count_ == 0 && !busy_; });
}

std::uint64_t TruthWriter::lines_written() const noexcept {
    std::lock_guard lock(mutex_);
    return written_;
}

std::uint64_t TruthWriter::overflows() const noexcept {
    std::lock_guard lock(mutex_);
    return overflows_;
}

void TruthWriter::run() {
    TruthRecord local;
    local.dots.reserve(max_dots_);
    std::unique_lock lock(mutex_);
    for (;;) {
        wake_.wait(lock, [this] { return stop_ || count_ > 0; });
        if (count_ == 0 && stop_) break;
        busy_ = true;
        while (count_ > 0) {
            const TruthRecord& r = ring_[head_];
            copy_record(local, r, r.dots, max_dots_);
            local.dots_total = r.dots_total;
            head_ = (head_ + 1) % ring_.size();
            --count_;
            lock.unlock();
            write_line(local);
            lock.lock();
            ++written_;
        }
        lock.unlock();
        std::fflush(file_);  // a reader (the tests, a plotting script) sees whole lines
        lock.lock();
        busy_ = false;
        idle_.notify_all();
    }
    busy_ = false;
    idle_.notify_all();
}

void TruthWriter::write_line(const TruthRecord& r) {
    line_.clear();
    append(line_, "{\"seq\":%llu,\"fate\":\"%s\",\"buffer\":%d,", static_cast<unsigned long long>(r.sequence),
           to_string(r.fate), r.buffer);
    append(line_, "\"start_us\":%llu,\"mid_exposure_us\":%llu,", static_cast<unsigned long long>(r.start_us),
           static_cast<unsigned long long>(r.mid_exposure_us));
    append(line_, "\"reported_start_us\":%llu,\"reported_mid_exposure_us\":%llu,\"ready_us\":%llu,",
           static_cast<unsigned long long>(r.reported_start_us),
           static_cast<unsigned long long>(r.reported_mid_exposure_us),
           static_cast<unsigned long long>(r.ready_us));
    append(line_, "\"sent_us\":%llu,", static_cast<unsigned long long>(r.sent_us));
    append(line_, "\"exposure_us\":%u,\"gain\":%.3f,", r.exposure_us, r.gain_milli / 1000.0);
    append(line_, "\"angle_rad\":%.17g,\"angle_deg\":%.15g,", r.angle_rad,
           r.angle_rad * 180.0 / std::numbers::pi);
    append(line_, "\"scene\":\"%s\",\"coax\":%.6g,\"photo\":%.6g,\"line\":%.6g,", scene_name(r.scene),
           r.coax_light, r.photo_light, r.line_light);
    append(line_, "\"performance_time_s\":%.6f,\"dots_total\":%u,\"dots\":[", r.performance_time_s,
           r.dots_total);
    for (std::size_t i = 0; i < r.dots.size(); ++i) {
        const DotTruth& d = r.dots[i];
        append(line_, "%s{\"id\":%u,\"x\":%.4f,\"y\":%.4f,\"visible\":%s,\"peak\":%.2f}", i == 0 ? "" : ",",
               d.id, d.x_px, d.y_px, d.visible ? "true" : "false", d.peak);
    }
    line_ += "]}\n";
    std::fwrite(line_.data(), 1, line_.size(), file_);
}

}  // namespace emask::sim::camera_internal
