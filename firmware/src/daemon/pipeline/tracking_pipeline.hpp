// TrackingPipeline: emaskd's per-frame tracking path (docs/firmware-pipeline.md).
//
// On the control thread, for every camera frame: track the spots (or detect
// them until the first are found), turn them into the protocol's SpotRecords,
// post them to the HID service (FrameSink) and append one CSV row per spot to
// the session's track file (RecordSink).
//
// Real-time contract: the constructor reserves everything (the tracker's
// scratch for max_width_px x max_height_px, the record and CSV buffers);
// on_frame() allocates nothing, takes no lock of its own and does no I/O.
// begin() and reseed() are command handlers: they may allocate on error.
// Not thread-safe: one thread (the control loop) owns it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/common/sinks.hpp"
#include "emask/drivers/camera.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/command.hpp"
#include "emask/tracker/tracker.hpp"

namespace emask::firmware::daemon {

struct TrackingPipelineConfig {
    tracker::TrackerConfig tracker;                     // max_spots etc.
    std::uint32_t max_width_px = 0, max_height_px = 0;  // reserve() size; larger frames are unreadable
    std::string_view record_file = "tracks.csv";
};

struct TrackingCounters {
    std::uint64_t frames = 0, frames_posted = 0, frames_not_posted = 0 /* FrameSink refused */,
                  frames_recorded = 0, frames_not_recorded = 0 /* RecordSink refused */,
                  frames_unreadable = 0 /* no 8-bit luma, size mismatch */, detections = 0,
                  spots_lost_events = 0, spots_reacquired_events = 0,
                  camera_frames_dropped = 0 /* sum of meta.dropped_before */;
    std::uint32_t spots = 0;  // tracked set size
    // Extensions.
    std::uint64_t frames_idle = 0;          // on_frame() before begin(): ignored
    std::uint64_t record_chunks = 0;        // append_record() calls accepted
    std::uint64_t coordinates_clamped = 0;  // spot positions outside the wire's 24-bit range (clamped)
};

struct TrackingFrameResult {
    bool used = false;  // the frame was tracked (or searched for spots)
    std::uint32_t spots = 0, tracked = 0, lost = 0, reacquired = 0;
    bool seeded = false;  // detection found the first spots in this frame
    bool posted = false;
    bool recorded = false;  // every CSV row of the frame was accepted (true for a frame with no spots)
};

class TrackingPipeline {
public:
    // Bytes one CSV row can take at most (the buffer is max_spots rows of this).
    static constexpr std::size_t kMaxCsvRowBytes = 160;

    // Allocates everything (tracker reserve, spot and text buffers).
    explicit TrackingPipeline(const TrackingPipelineConfig& config);

    // Not copyable or movable: the control loop owns one for the daemon's life.
    TrackingPipeline(const TrackingPipeline&) = delete;
    TrackingPipeline& operator=(const TrackingPipeline&) = delete;

    // Starts a run. Empty seeds: detect automatically (up to request.max_spots, the brightest kept) on each
    // frame until at least one spot is found; the rows before are still recorded/posted as frames with 0
    // spots. Non-empty: tracker set_seeds (error text naming the seed index and reason, e.g. "seed 3 (id 7):
    // duplicate id"; empty string on success). Writes the CSV header into the record file first (via the
    // RecordSink). Errors (nothing starts): request.max_spots 0 or above the tracker's max_spots; a bad seed
    // (as reseed()); the RecordSink refusing the header.
    std::string begin(const protocol::hid::StartTracking& request, std::span<const tracker::Seed> seeds,
                      RecordSink& records);
    // Live set-spots while tracking. Non-empty: replaces the tracked set
    // (same errors as begin(), nothing changes on error). Empty: back to
    // automatic detection. Error when not running.
    std::string reseed(std::span<const tracker::Seed> seeds);
    // Ends the run: later frames are counted as idle until the next begin().
    void end() noexcept;
    bool running() const noexcept { return running_; }

    // One frame (luma from view.luma8(); Gray8View over it). Builds the protocol SpotRecords (q10 coords via
    // the protocol's coordinate helpers in protocol/hid/coordinates.hpp, rms radius q4, tracker state ->
    // protocol state, merged/near_edge flags, intensity), the FrameHeader (frame_seq = sequence mod 2^32,
    // timestamp = meta.mid_exposure_us, exposure, size) and posts it to `frames`; formats the CSV rows (one
    // per spot, lost ones too) into a pre-reserved buffer and appends it to `records`. Unreadable frames (no
    // 8-bit luma in place, YUYV's step-2 luma, larger than reserved) are counted and neither posted nor
    // recorded.
    TrackingFrameResult on_frame(const drivers::FrameView& view, const drivers::FrameMeta& meta,
                                 drivers::MonotonicUs dequeued_us, FrameSink& frames, RecordSink& records);

    // "frame_seq,mid_exposure_us,spot_id,state,x_px,y_px,intensity_dn,rms_radius_px,flags\n"
    static std::string_view csv_header();
    const TrackingCounters& counters() const noexcept;
    nlohmann::json summary_json() const;  // counters etc., for metadata.json

    // The records of the last frame, as posted (for tests and the control loop).
    std::span<const protocol::hid::SpotRecord> last_records() const noexcept {
        return {records_.data(), record_count_};
    }

private:
    std::string check_and_set(std::span<const tracker::Seed> seeds);
    std::size_t format_rows(const protocol::hid::FrameHeader& header) noexcept;
    bool append_rows(std::size_t bytes, RecordSink& records) noexcept;

    TrackingPipelineConfig config_;
    std::string record_file_;  // owns the name (config_.record_file is cleared)
    tracker::Tracker tracker_;
    std::vector<protocol::hid::SpotRecord> records_;  // max_spots, fixed
    std::size_t record_count_ = 0;
    std::vector<char> csv_;  // max_spots * kMaxCsvRowBytes, fixed
    TrackingCounters counters_;
    std::uint16_t max_spots_ = 0;  // of this run (request.max_spots)
    bool running_ = false;
    bool auto_detect_ = false;  // no seeds: detect until spots are found
    std::uint32_t last_width_px_ = 0, last_height_px_ = 0;
};

}  // namespace emask::firmware::daemon
