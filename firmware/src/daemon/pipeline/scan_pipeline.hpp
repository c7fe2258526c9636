// ScanPipeline: emaskd's per-frame slit-scan path (docs/firmware-pipeline.md).
//
// For every camera frame during a scan: take the turntable angle at the
// frame's mid-exposure (the control loop asks the turntable), hand the frame
// to the SlitScanAssembler and log the angle. The angle log is what lets the
// host (and `emask slitscan --angles`) rebuild the panorama from raw frames.
//
// Real-time contract: the constructor allocates the assembler and the angle
// log (max_frames rows); on_frame() allocates nothing, takes no lock and
// does no I/O. angles_csv() and summary_json() allocate (end of scan only).
// Not thread-safe: one thread (the control loop) owns it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "emask/drivers/angle_history.hpp"
#include "emask/drivers/camera.hpp"
#include "emask/firmware/slitscan.hpp"

namespace emask::firmware::daemon {

struct ScanPipelineConfig {
    firmware::PanoramaGeometry geometry;
    std::size_t max_frames = 16384;  // angle log rows; later frames are still assembled, not logged
};

struct ScanCounters {
    std::uint64_t frames = 0, frames_used = 0, angle_errors = 0, frames_unreadable = 0,
                  camera_frames_dropped = 0;
    // Extensions.
    std::uint64_t frames_rejected = 0;  // the assembler refused the slit for another reason (after finish())
    std::uint64_t angles_not_logged = 0;  // frames past max_frames: assembled, but not in angles_csv()
};

struct ScanFrameResult {
    bool used = false;  // the slit advanced the scan
    firmware::SlitScanError error = firmware::SlitScanError::kNone;
    drivers::AngleError angle_error = drivers::AngleError::kOk;
};

class ScanPipeline {
public:
    // Allocates the assembler and the angle log (max_frames rows).
    explicit ScanPipeline(const ScanPipelineConfig& config);
    bool ok() const noexcept;
    std::string geometry_error() const;  // empty when ok()

    void begin();  // reset for a new scan

    // angle = turntable.angle_at(meta.mid_exposure_us). A frame with !angle.ok() is counted, logged in angles
    // (as error) and not used. A frame the assembler cannot read (mono8 geometry: no 8-bit luma with step 1,
    // i.e. not mono8/yuv420/nv12; rgb888 geometry: not kRgb888; a size that differs from the geometry) is
    // counted unreadable and logged with used = 0.
    ScanFrameResult on_frame(const drivers::FrameView& view, const drivers::FrameMeta& meta,
                             const drivers::AngleAt& angle);

    double progress() const noexcept;  // 0..1 of (360 + margin) degrees travelled
    bool complete() const noexcept;    // 360 + margin reached
    firmware::PanoramaResult finish() noexcept;

    // Header "frame,angle_deg,mid_exposure_us,sequence,used,angle_error", one
    // row per frame handed in (frame = index). angle_deg is the unwrapped
    // angle in shortest round-trip form, empty when the angle was an error;
    // used is 1/0; angle_error is "ok", "empty", "too-old", "too-new" or "gap"
    // (drivers::AngleError).
    // NOT readable by `emask slitscan --angles` (it accepts exactly two
    // columns): use slitscan_angles_csv() for that.
    std::string angles_csv() const;
    // The `emask slitscan --angles` format: header "frame,angle_deg", one row
    // per frame with a valid angle and a readable image (frame = row index),
    // i.e. for raw frames stored for exactly those frames, in order.
    std::string slitscan_angles_csv() const;

    nlohmann::json summary_json() const;  // stats of the assembler + counters
    const ScanCounters& counters() const noexcept;
    const firmware::PanoramaGeometry& geometry() const noexcept { return assembler_.geometry(); }

private:
    struct AngleRow {
        double angle_deg = 0;
        drivers::MonotonicUs mid_exposure_us = 0;
        std::uint64_t sequence = 0;
        drivers::AngleError error = drivers::AngleError::kOk;
        bool readable = false;
        bool used = false;
    };
    void log(const drivers::FrameMeta& meta, const drivers::AngleAt& angle, bool readable,
             bool used) noexcept;
    double completion_deg() const noexcept;

    firmware::SlitScanAssembler assembler_;
    std::vector<AngleRow> angles_;  // max_frames, fixed
    std::size_t angle_count_ = 0;
    ScanCounters counters_;
};

}  // namespace emask::firmware::daemon
