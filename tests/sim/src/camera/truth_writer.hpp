// The camera's truth file writer: one JSON line per frame, written by its
// own thread so the frame path never waits for the disk. The frame thread
// copies a record into a fixed ring (no allocation: the dot vectors keep
// their reserved capacity); a full ring loses the line and counts it.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/sim/render.hpp"

namespace emask::sim::camera_internal {

enum class FrameFate : std::uint8_t {
    kDelivered,  // rendered and sent
    kDropFault,  // camera.drop
    kNoBuffer,   // the client held every buffer
    kLate,       // the simulator fell behind real time
};
const char* to_string(FrameFate fate) noexcept;  // "delivered", "drop-fault", "no-buffer", "late"

struct TruthRecord {
    std::uint64_t sequence = 0;
    FrameFate fate = FrameFate::kDelivered;
    std::int32_t buffer = -1;  // -1 when not delivered
    drivers::MonotonicUs start_us = 0;
    drivers::MonotonicUs mid_exposure_us = 0;
    drivers::MonotonicUs reported_start_us = 0;
    drivers::MonotonicUs reported_mid_exposure_us = 0;
    drivers::MonotonicUs ready_us = 0;
    drivers::MonotonicUs sent_us = 0;  // when the FrameReady went out; 0 when not delivered
    std::uint32_t exposure_us = 0;
    std::uint32_t gain_milli = 0;
    double angle_rad = 0;
    SceneKind scene = SceneKind::kTracking;
    double coax_light = 0;
    double photo_light = 0;
    double line_light = 0;
    double performance_time_s = 0;
    std::uint32_t dots_total = 0;  // dots the renderer reported (dots may hold fewer)
    std::vector<DotTruth> dots;
};

class TruthWriter {
public:
    // Opens (truncates) `path`. Errors: kIo naming the path.
    static drivers::Expected<std::unique_ptr<TruthWriter>> open(const std::string& path,
                                                                std::size_t queue_frames,
                                                                std::size_t max_dots);
    ~TruthWriter();  // writes what is queued, flushes, joins
    TruthWriter(const TruthWriter&) = delete;
    TruthWriter& operator=(const TruthWriter&) = delete;

    // Copies `record` into the queue; false (and counted) when the queue is full.
    // `dots` beyond max_dots are left out (dots_total keeps the count).
    bool push(const TruthRecord& record, const std::vector<DotTruth>& dots) noexcept;
    bool flush(int timeout_ms);
    std::uint64_t lines_written() const noexcept;
    std::uint64_t overflows() const noexcept;
    const std::string& path() const noexcept { return path_; }

private:
    TruthWriter(std::string path, std::FILE* file, std::size_t queue_frames, std::size_t max_dots);
    void run();
    void write_line(const TruthRecord& r);

    std::string path_;
    std::FILE* file_;
    std::size_t max_dots_;
    std::vector<TruthRecord> ring_;
    std::size_t head_ = 0;
    std::size_t count_ = 0;
    bool busy_ = false;  // the writer holds a record outside the ring or has unflushed data
    bool stop_ = false;
    std::uint64_t written_ = 0;
    std::uint64_t overflows_ = 0;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    std::condition_variable idle_;
    std::string line_;  // the writer thread's formatting buffer
    std::thread thread_;
};

}  // namespace emask::sim::camera_internal
