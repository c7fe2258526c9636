#include "daemon/pipeline/tracking_pipeline.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "emask/protocol/hid/coordinates.hpp"

namespace emask::firmware::daemon {

namespace hid = protocol::hid;

namespace {

constexpr std::string_view kCsvHeader =
    "frame_seq,mid_exposure_us,spot_id,state,x_px,y_px,intensity_dn,rms_radius_px,flags\n";

// CSV flag bits (the tracker's, not the wire's bit positions).
constexpr unsigned kCsvMerged = 1U;
constexpr unsigned kCsvNearEdge = 2U;

hid::SpotState to_protocol(tracker::SpotState state) noexcept {
    switch (state) {
        case tracker::SpotState::kTracked: return hid::SpotState::kTracked;
        case tracker::SpotState::kLost: return hid::SpotState::kLost;
        case tracker::SpotState::kReacquired: return hid::SpotState::kReacquired;
    }
    return hid::SpotState::kLost;
}

// Pixels to the wire quantum; out-of-range values are clamped (and counted),
// never dropped, so the record count always equals the tracked set.
std::int32_t to_q10(double px, std::uint64_t& clamped) noexcept {
    const protocol::Result<std::int32_t> q = hid::px_to_q10(px);
    if (q.ok()) return q.value();
    ++clamped;
    if (std::isnan(px)) return 0;
    return px < 0 ? hid::kCoordMinQ10 : hid::kCoordMaxQ10;
}

std::uint32_t to_intensity_dn(double intensity) noexcept {
    if (!(intensity > 0)) return 0;  // also NaN
    constexpr double kMax = static_cast<double>(std::numeric_limits<std::uint32_t>::max());
    return static_cast<std::uint32_t>(std::min(std::round(intensity), kMax));
}

hid::SpotRecord to_record(const tracker::Spot& spot, std::uint64_t& clamped) noexcept {
    hid::SpotRecord r;
    r.id = spot.id;
    r.state = to_protocol(spot.state);
    r.merged = (spot.flags & tracker::spot_flags::kMerged) != 0;
    r.near_edge = (spot.flags & tracker::spot_flags::kNearEdge) != 0;
    const protocol::Result<std::uint8_t> q4 = hid::rms_radius_px_to_q4(spot.size_px);
    r.rms_radius_q4_px = q4.ok() ? q4.value() : 0;
    r.x_q10_px = to_q10(spot.x_px, clamped);
    r.y_q10_px = to_q10(spot.y_px, clamped);
    r.intensity_dn = to_intensity_dn(spot.intensity);
    return r;
}

// Appends to a buffer that is known to be large enough (rows are bounded).
class RowWriter {
public:
    explicit RowWriter(char* out) : out_(out), start_(out) {}
    template <typename Int>
    void integer(Int value) {
        out_ = std::to_chars(out_, out_ + 24, value).ptr;
    }
    // `whole` then '.' then `fraction` zero-padded to `decimals` digits.
    void decimal(bool negative, std::uint64_t whole, std::uint64_t fraction, int decimals) {
        if (negative) put('-');
        integer(whole);
        put('.');
        char digits[20];
        for (int i = decimals - 1; i >= 0; --i, fraction /= 10)
            digits[i] = static_cast<char>('0' + fraction % 10);
        text({digits, static_cast<std::size_t>(decimals)});
    }
    // q10 px (1/1024) with 6 decimals, rounded half away from zero, by
    // integer arithmetic (q10 * 10^6 / 1024 = q10 * 15625 / 16): exact and
    // several times faster than formatting a double.
    void q10_px(std::int32_t q10) {
        const std::uint64_t magnitude = static_cast<std::uint64_t>(q10 < 0 ? -std::int64_t{q10} : q10);
        const std::uint64_t micro = (magnitude * 15625 + 8) / 16;
        decimal(q10 < 0 && micro != 0, micro / 1'000'000, micro % 1'000'000, 6);
    }
    // q4 px (1/16) with 4 decimals: exact (1/16 = 0.0625).
    void q4_px(std::uint8_t q4) { decimal(false, q4 / 16U, (q4 % 16U) * 625U, 4); }
    void text(std::string_view s) {
        std::memcpy(out_, s.data(), s.size());
        out_ += s.size();
    }
    void put(char c) { *out_++ = c; }
    std::size_t written() const { return static_cast<std::size_t>(out_ - start_); }

private:
    char* out_;
    char* start_;
};

std::string seed_error(std::span<const tracker::Seed> seeds, std::size_t index, tracker::TrackerError error,
                       std::uint32_t width_px, std::uint32_t height_px) {
    const tracker::Seed& s = seeds[index];
    std::string why;
    switch (error) {
        case tracker::TrackerError::kDuplicateId: why = "duplicate id"; break;
        case tracker::TrackerError::kBadCoordinate:
            why = "coordinate (" + std::to_string(s.x_px) + ", " + std::to_string(s.y_px) + ") px is ";
            why += width_px > 0 ? "not finite or outside the " + std::to_string(width_px) + "x" +
                                      std::to_string(height_px) + " frame"
                                : "not finite";
            break;
        default: why = tracker::to_string(error); break;
    }
    return "seed " + std::to_string(index) + " (id " + std::to_string(s.id) + "): " + why;
}

}  // namespace

TrackingPipeline::TrackingPipeline(const TrackingPipelineConfig& config)
    : config_(config), record_file_(config.record_file), tracker_(config.tracker) {
    config_.record_file = {};  // record_file_ owns the name
    if (config_.max_width_px > 0 && config_.max_height_px > 0)
        tracker_.reserve(static_cast<int>(config_.max_width_px), static_cast<int>(config_.max_height_px));
    const std::size_t capacity = std::max<std::size_t>(config_.tracker.max_spots, 1);
    records_.resize(capacity);
    csv_.resize(capacity * kMaxCsvRowBytes);
}

std::string_view TrackingPipeline::csv_header() { return kCsvHeader; }

const TrackingCounters& TrackingPipeline::counters() const noexcept { return counters_; }

std::string TrackingPipeline::check_and_set(std::span<const tracker::Seed> seeds) {
    if (seeds.size() > max_spots_)
        return std::to_string(seeds.size()) + " seeds exceed max_spots " + std::to_string(max_spots_);
    // Bounds are checked against the frame size when one is known (the last
    // frame, else the reserved maximum); set_seeds checks the rest.
    const std::uint32_t w = last_width_px_ > 0 ? last_width_px_ : config_.max_width_px;
    const std::uint32_t h = last_width_px_ > 0 ? last_height_px_ : config_.max_height_px;
    std::size_t bad = 0;
    tracker::TrackerError e = tracker::TrackerError::kNone;
    if (w > 0 && h > 0) e = tracker::check_seeds(seeds, static_cast<int>(w), static_cast<int>(h), &bad);
    if (e == tracker::TrackerError::kNone) e = tracker_.set_seeds(seeds, &bad);
    if (e == tracker::TrackerError::kTooManySeeds)
        return std::to_string(seeds.size()) + " seeds exceed the tracker's max_spots " +
               std::to_string(tracker_.config().max_spots);
    if (e != tracker::TrackerError::kNone) return seed_error(seeds, bad, e, w, h);
    return {};
}

std::string TrackingPipeline::begin(const hid::StartTracking& request, std::span<const tracker::Seed> seeds,
                                    RecordSink& records) {
    running_ = false;
    const std::size_t capacity = records_.size();
    if (request.max_spots == 0) return "start-tracking: max_spots 0: must be at least 1";
    if (request.max_spots > capacity)
        return "start-tracking: max_spots " + std::to_string(request.max_spots) +
               " exceeds the tracker capacity " + std::to_string(capacity);
    // Detection keeps the tracker's max_spots brightest, so the tracker is
    // rebuilt (allocating, here and not per frame) when the run asks for
    // fewer than the last one.
    if (tracker_.config().max_spots != request.max_spots) {
        tracker::TrackerConfig cfg = config_.tracker;
        cfg.max_spots = request.max_spots;
        tracker_ = tracker::Tracker(cfg);
        if (config_.max_width_px > 0 && config_.max_height_px > 0)
            tracker_.reserve(static_cast<int>(config_.max_width_px), static_cast<int>(config_.max_height_px));
    }
    max_spots_ = request.max_spots;
    if (std::string error = check_and_set(seeds); !error.empty()) return "start-tracking: " + error;
    if (!records.append_record(record_file_, kCsvHeader))
        return "start-tracking: record file " + record_file_ + ": the session refused the CSV header";
    counters_ = TrackingCounters{};
    counters_.spots = static_cast<std::uint32_t>(seeds.size());
    record_count_ = 0;
    auto_detect_ = seeds.empty();
    running_ = true;
    return {};
}

std::string TrackingPipeline::reseed(std::span<const tracker::Seed> seeds) {
    if (!running_) return "set-spots: not tracking";
    if (seeds.empty()) {
        (void)tracker_.set_seeds({});
        auto_detect_ = true;
        counters_.spots = 0;
        return {};
    }
    if (std::string error = check_and_set(seeds); !error.empty()) return "set-spots: " + error;
    auto_detect_ = false;
    counters_.spots = static_cast<std::uint32_t>(seeds.size());
    return {};
}

void TrackingPipeline::end() noexcept { running_ = false; }

TrackingFrameResult TrackingPipeline::on_frame(const drivers::FrameView& view, const drivers::FrameMeta& meta,
                                               drivers::MonotonicUs dequeued_us, FrameSink& frames,
                                               RecordSink& records) {
    TrackingFrameResult result;
    ++counters_.frames;
    counters_.camera_frames_dropped += meta.dropped_before;
    if (!running_) {
        ++counters_.frames_idle;
        return result;
    }
    // The tracker reads 8-bit pixels in place with a row stride only: YUYV's
    // interleaved luma (step 2) would need a copy, and a frame larger than
    // reserved would make the detector allocate.
    const std::optional<drivers::LumaView> luma = view.luma8();
    const bool fits = (config_.max_width_px == 0 || view.width_px <= config_.max_width_px) &&
                      (config_.max_height_px == 0 || view.height_px <= config_.max_height_px);
    if (!luma || luma->step_bytes != 1 || luma->width_px == 0 || luma->height_px == 0 ||
        luma->stride_bytes < luma->width_px || luma->width_px > 0xFFFF || luma->height_px > 0xFFFF || !fits) {
        ++counters_.frames_unreadable;
        return result;
    }
    const tracker::Gray8View gray(luma->data, static_cast<int>(luma->width_px),
                                  static_cast<int>(luma->height_px),
                                  static_cast<std::ptrdiff_t>(luma->stride_bytes));
    last_width_px_ = luma->width_px;
    last_height_px_ = luma->height_px;
    result.used = true;

    std::span<const tracker::Spot> spots;
    if (auto_detect_ && tracker_.spots().empty()) {
        ++counters_.detections;
        result.seeded = tracker_.detect_and_seed(gray) > 0;
        spots = tracker_.spots();
    } else {
        spots = tracker_.track(gray);
    }

    record_count_ = std::min(spots.size(), records_.size());
    for (std::size_t i = 0; i < record_count_; ++i) {
        const tracker::Spot& s = spots[i];
        records_[i] = to_record(s, counters_.coordinates_clamped);
        switch (s.state) {
            case tracker::SpotState::kTracked: ++result.tracked; break;
            case tracker::SpotState::kLost:
                ++result.lost;
                if (s.frames_lost == 1) ++counters_.spots_lost_events;
                break;
            case tracker::SpotState::kReacquired:
                ++result.reacquired;
                ++counters_.spots_reacquired_events;
                break;
        }
    }
    result.spots = static_cast<std::uint32_t>(record_count_);
    counters_.spots = result.spots;

    hid::FrameHeader header;
    header.frame_seq = static_cast<std::uint32_t>(meta.sequence);  // mod 2^32
    header.timestamp_us = meta.mid_exposure_us;
    header.exposure_us = meta.exposure_us;
    header.width_px = static_cast<std::uint16_t>(luma->width_px);
    header.height_px = static_cast<std::uint16_t>(luma->height_px);
    const std::span<const hid::SpotRecord> posted = last_records();
    result.posted = frames.post_frame(header, posted, dequeued_us, drivers::monotonic_now_us());
    ++(result.posted ? counters_.frames_posted : counters_.frames_not_posted);

    result.recorded = record_count_ == 0 || append_rows(format_rows(header), records);
    ++(result.recorded ? counters_.frames_recorded : counters_.frames_not_recorded);
    return result;
}

std::size_t TrackingPipeline::format_rows(const hid::FrameHeader& header) noexcept {
    RowWriter w(csv_.data());
    for (std::size_t i = 0; i < record_count_; ++i) {
        const hid::SpotRecord& r = records_[i];
        w.integer(header.frame_seq);
        w.put(',');
        w.integer(header.timestamp_us);
        w.put(',');
        w.integer(r.id);
        w.put(',');
        w.text(hid::to_string(r.state));
        w.put(',');
        // The streamed (quantised) values: 6 decimals of q10/1024 let the
        // host recover the wire's q10 exactly (round(x * 1024)).
        w.q10_px(r.x_q10_px);
        w.put(',');
        w.q10_px(r.y_q10_px);
        w.put(',');
        w.integer(r.intensity_dn);
        w.put(',');
        w.q4_px(r.rms_radius_q4_px);
        w.put(',');
        w.integer((r.merged ? kCsvMerged : 0U) | (r.near_edge ? kCsvNearEdge : 0U));
        w.put('\n');
    }
    return w.written();
}

bool TrackingPipeline::append_rows(std::size_t bytes, RecordSink& records) noexcept {
    const std::string_view all(csv_.data(), bytes);
    const std::size_t slot = records.record_slot_bytes();
    std::size_t start = 0;
    while (start < all.size()) {
        std::size_t end = all.size();
        if (end - start > slot) {
            // The last whole line that fits the slot; none fits: refused.
            const std::size_t newline =
                slot == 0 ? std::string_view::npos : all.rfind('\n', start + slot - 1);
            if (newline == std::string_view::npos || newline < start) return false;
            end = newline + 1;
        }
        if (!records.append_record(record_file_, all.substr(start, end - start))) return false;
        ++counters_.record_chunks;
        start = end;
    }
    return true;
}

nlohmann::json TrackingPipeline::summary_json() const {
    const TrackingCounters& c = counters_;
    const tracker::DetectionStats& d = tracker_.detection_stats();
    return {{"record_file", record_file_},
            {"max_spots", max_spots_},
            {"auto_detect", auto_detect_},
            {"spots", c.spots},
            {"frames", c.frames},
            {"frames_posted", c.frames_posted},
            {"frames_not_posted", c.frames_not_posted},
            {"frames_recorded", c.frames_recorded},
            {"frames_not_recorded", c.frames_not_recorded},
            {"frames_unreadable", c.frames_unreadable},
            {"frames_idle", c.frames_idle},
            {"record_chunks", c.record_chunks},
            {"coordinates_clamped", c.coordinates_clamped},
            {"detections", c.detections},
            {"spots_lost_events", c.spots_lost_events},
            {"spots_reacquired_events", c.spots_reacquired_events},
            {"camera_frames_dropped", c.camera_frames_dropped},
            {"last_detection",
             {{"components", d.components},
              {"accepted", d.accepted},
              {"rejected_area", d.rejected_area},
              {"rejected_shape", d.rejected_shape},
              {"rejected_peak", d.rejected_peak},
              {"rejected_centroid", d.rejected_centroid},
              {"overflow_runs", d.overflow_runs},
              {"background_dn", d.background_dn},
              {"noise_dn", d.noise_dn}}}};
}

}  // namespace emask::firmware::daemon
