#include "daemon/pipeline/scan_pipeline.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace emask::firmware::daemon {

namespace {

// The frame as the assembler reads it, or nothing when it cannot be read in
// place: mono8 needs a contiguous 8-bit luma (YUYV's step-2 luma is not),
// rgb888 the packed kRgb888 plane.
bool slit_view_of(const drivers::FrameView& view, SlitPixelFormat format, SlitFrameView& out) noexcept {
    out.format = format;
    if (format == SlitPixelFormat::kMono8) {
        const std::optional<drivers::LumaView> luma = view.luma8();
        if (!luma || luma->step_bytes != 1 || luma->data == nullptr) return false;
        out.data = luma->data;
        out.width_px = luma->width_px;
        out.height_px = luma->height_px;
        out.stride_bytes = luma->stride_bytes;
        return true;
    }
    if (view.format != drivers::PixelFormat::kRgb888 || view.plane_count == 0 ||
        view.planes[0].data == nullptr)
        return false;
    out.data = view.planes[0].data;
    out.width_px = view.width_px;
    out.height_px = view.height_px;
    out.stride_bytes = view.planes[0].stride_bytes;
    return true;
}

bool unreadable(SlitScanError e) noexcept {
    return e == SlitScanError::kNullFrame || e == SlitScanError::kSizeMismatch ||
           e == SlitScanError::kFormatMismatch;
}

// Short CSV tokens (drivers::to_string() gives sentences, for logs).
const char* angle_error_token(drivers::AngleError error) noexcept {
    switch (error) {
        case drivers::AngleError::kOk: return "ok";
        case drivers::AngleError::kEmpty: return "empty";
        case drivers::AngleError::kTooOld: return "too-old";
        case drivers::AngleError::kTooNew: return "too-new";
        case drivers::AngleError::kGap: return "gap";
    }
    return "unknown";
}

void append_number(std::string& out, double value) {
    char buffer[32];
    const auto r = std::to_chars(buffer, buffer + sizeof buffer, value);  // shortest round-trip
    out.append(buffer, r.ptr);
}

}  // namespace

ScanPipeline::ScanPipeline(const ScanPipelineConfig& config)
    : assembler_(config.geometry), angles_(config.max_frames) {}

bool ScanPipeline::ok() const noexcept { return assembler_.ok(); }

std::string ScanPipeline::geometry_error() const { return check_geometry(assembler_.geometry()); }

const ScanCounters& ScanPipeline::counters() const noexcept { return counters_; }

void ScanPipeline::begin() {
    assembler_.reset();
    angle_count_ = 0;
    counters_ = ScanCounters{};
}

void ScanPipeline::log(const drivers::FrameMeta& meta, const drivers::AngleAt& angle, bool readable,
                       bool used) noexcept {
    if (angle_count_ == angles_.size()) {
        ++counters_.angles_not_logged;
        return;
    }
    angles_[angle_count_++] = {
        angle.angle_deg, meta.mid_exposure_us, meta.sequence, angle.error, readable, used};
}

ScanFrameResult ScanPipeline::on_frame(const drivers::FrameView& view, const drivers::FrameMeta& meta,
                                       const drivers::AngleAt& angle) {
    ScanFrameResult result;
    ++counters_.frames;
    counters_.camera_frames_dropped += meta.dropped_before;
    result.angle_error = angle.error;
    if (!angle.ok()) {
        ++counters_.angle_errors;
        log(meta, angle, false, false);
        return result;
    }
    SlitFrameView slit;
    if (!slit_view_of(view, assembler_.geometry().format, slit)) {
        ++counters_.frames_unreadable;
        result.error = SlitScanError::kFormatMismatch;
        log(meta, angle, false, false);
        return result;
    }
    const std::uint64_t used_before = assembler_.stats().frames_used;
    result.error = assembler_.add_slit(slit, angle.angle_deg);
    if (result.error != SlitScanError::kNone) {
        ++(unreadable(result.error) ? counters_.frames_unreadable : counters_.frames_rejected);
        log(meta, angle, unreadable(result.error) ? false : true, false);
        return result;
    }
    result.used = assembler_.stats().frames_used > used_before;
    if (result.used) ++counters_.frames_used;
    log(meta, angle, true, result.used);
    return result;
}

double ScanPipeline::completion_deg() const noexcept {
    // The assembler's own end: 360° plus the whole margin columns plus one
    // column (slitscan.cpp), so that progress() reaches 1 exactly when it
    // stops using slits.
    const PanoramaGeometry& g = assembler_.geometry();
    if (g.columns_per_turn == 0) return 360.0;
    const double column_deg = 360.0 / g.columns_per_turn;
    const double margin_columns = std::floor(g.margin_deg / column_deg + 1e-9);
    return 360.0 + margin_columns * column_deg + column_deg;
}

double ScanPipeline::progress() const noexcept {
    if (!ok()) return 0.0;
    return std::clamp(assembler_.stats().travel_deg / completion_deg(), 0.0, 1.0);
}

bool ScanPipeline::complete() const noexcept {
    return ok() && assembler_.stats().travel_deg >= completion_deg();
}

PanoramaResult ScanPipeline::finish() noexcept { return assembler_.finish(); }

std::string ScanPipeline::angles_csv() const {
    std::string out = "frame,angle_deg,mid_exposure_us,sequence,used,angle_error\n";
    out.reserve(out.size() + angle_count_ * 64);
    for (std::size_t i = 0; i < angle_count_; ++i) {
        const AngleRow& r = angles_[i];
        out += std::to_string(i);
        out += ',';
        if (r.error == drivers::AngleError::kOk) append_number(out, r.angle_deg);
        out += ',';
        out += std::to_string(r.mid_exposure_us);
        out += ',';
        out += std::to_string(r.sequence);
        out += r.used ? ",1," : ",0,";
        out += angle_error_token(r.error);
        out += '\n';
    }
    return out;
}

std::string ScanPipeline::slitscan_angles_csv() const {
    std::string out = "frame,angle_deg\n";
    std::size_t row = 0;
    for (std::size_t i = 0; i < angle_count_; ++i) {
        const AngleRow& r = angles_[i];
        if (r.error != drivers::AngleError::kOk || !r.readable) continue;
        out += std::to_string(row++);
        out += ',';
        append_number(out, r.angle_deg);
        out += '\n';
    }
    return out;
}

nlohmann::json ScanPipeline::summary_json() const {
    const SlitScanStats s = assembler_.stats();
    const PanoramaGeometry& g = assembler_.geometry();
    return {{"geometry",
             {{"columns_per_turn", g.columns_per_turn},
              {"width_px", g.width_px},
              {"rows", g.rows},
              {"format", to_string(g.format)},
              {"slit_x_px", g.slit_x_px},
              {"slit_width_px", g.slit_width_px},
              {"margin_deg", g.margin_deg},
              {"max_gap_columns", g.max_gap_columns}}},
            {"assembler",
             {{"columns_filled", s.columns_filled},
              {"columns_void", s.columns_void},
              {"columns_blended", s.columns_blended},
              {"frames_used", s.frames_used},
              {"frames_not_advancing", s.frames_not_advancing},
              {"frames_past_end", s.frames_past_end},
              {"gaps_not_bridged", s.gaps_not_bridged},
              {"max_step_deg", s.max_step_deg},
              {"start_angle_deg", s.start_angle_deg},
              {"travel_deg", s.travel_deg},
              {"direction", to_string(s.direction)}}},
            {"frames", counters_.frames},
            {"frames_used", counters_.frames_used},
            {"angle_errors", counters_.angle_errors},
            {"frames_unreadable", counters_.frames_unreadable},
            {"frames_rejected", counters_.frames_rejected},
            {"angles_not_logged", counters_.angles_not_logged},
            {"camera_frames_dropped", counters_.camera_frames_dropped},
            {"progress", progress()},
            {"complete", complete()}};
}

}  // namespace emask::firmware::daemon
