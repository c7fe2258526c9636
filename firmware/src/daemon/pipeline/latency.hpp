// LatencyRecorder: the latency of tracked frames from the camera to the HID
// link (docs/firmware-pipeline.md "Latency").
//
// record() runs on the HID thread (as the FrameWrittenHook) while summary()
// runs on the control thread, so the recorder is lock-free: three histograms
// of atomic bins, allocated once at construction. Resolution: 1 µs bins below
// 10 ms, 100 µs bins from 10 ms to 1 s, one overflow bin above. A percentile
// is the LOWER edge of the bin holding its sample (nearest rank), so it is at
// most one bin below the truth (< 1 µs below 10 ms, < 100 µs up to 1 s); in
// the overflow bin it is the exact maximum. max_us is always exact.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include <nlohmann/json.hpp>

#include "daemon/common/sinks.hpp"

namespace emask::firmware::daemon {

struct LatencyPercentiles {
    std::uint64_t count = 0;
    double p50_us = 0, p90_us = 0, p99_us = 0, max_us = 0;
    // Samples whose later time stamp came before the earlier one (or was
    // missing, 0): not binned, not in count.
    std::uint64_t invalid = 0;
};

struct LatencySummary {
    LatencyPercentiles tracker;  // tracked - dequeued: tracker + encoding + queueing
    // written - dequeued: the daemon's whole software latency (target p99 <= 2 ms)
    LatencyPercentiles software;
    LatencyPercentiles end_to_end;  // written - mid_exposure: includes the sensor's exposure/2 + readout
};

// One lock-free latency histogram (the bins described above).
class LatencyHistogram {
public:
    static constexpr std::uint64_t kFineLimitUs = 10'000;       // 1 µs bins below this
    static constexpr std::uint64_t kCoarseLimitUs = 1'000'000;  // 100 µs bins below this
    static constexpr std::uint64_t kCoarseBinUs = 100;
    static constexpr std::size_t kBins =
        kFineLimitUs + (kCoarseLimitUs - kFineLimitUs) / kCoarseBinUs + 1;  // + overflow

    LatencyHistogram();
    void add(std::uint64_t latency_us) noexcept;
    void add_invalid() noexcept;
    LatencyPercentiles percentiles() const;
    void reset() noexcept;

    // Bin of a latency, and the lower edge of a bin (µs); for tests and docs.
    static std::size_t bin_of(std::uint64_t latency_us) noexcept;
    static double lower_edge_us(std::size_t bin) noexcept;

private:
    std::unique_ptr<std::atomic<std::uint64_t>[]> bins_;
    std::atomic<std::uint64_t> max_us_{0};
    std::atomic<std::uint64_t> invalid_{0};
};

class LatencyRecorder {  // thread-safe, lock-free (atomic histogram bins), allocation only at construction
public:
    LatencyRecorder();
    void record(const FrameTimes& times) noexcept;  // called on the HID thread (the FrameWrittenHook)
    LatencySummary summary() const;  // allocates a snapshot of the bins: not for the frame path
    void reset() noexcept;
    // {"tracker_us": {"count":..,"p50":..,"p90":..,"p99":..,"max":..,"invalid":..},
    //  "software_us": {...}, "end_to_end_us": {...}}
    nlohmann::json to_json() const;

private:
    LatencyHistogram tracker_;
    LatencyHistogram software_;
    LatencyHistogram end_to_end_;
};

}  // namespace emask::firmware::daemon
