#include "emask/firmware/slitscan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace emask::firmware {

namespace {

constexpr std::uint32_t kMaxColumns = 65536;
constexpr std::uint32_t kMaxRows = 16384;
constexpr std::uint32_t kMaxSlitWidth = 64;

// Modulo that is never negative: unwrapped column indices run below zero on
// tables turning at negative angles.
std::uint32_t wrap(std::int64_t k, std::uint32_t n) noexcept {
    const std::int64_t m = k % static_cast<std::int64_t>(n);
    return static_cast<std::uint32_t>(m < 0 ? m + n : m);
}

std::uint8_t to_byte(float v) noexcept {
    if (!(v > 0.0F)) return 0;
    if (v >= 255.0F) return 255;
    return static_cast<std::uint8_t>(v + 0.5F);
}

}  // namespace

std::uint32_t channels_of(SlitPixelFormat format) noexcept {
    return format == SlitPixelFormat::kRgb888 ? 3 : 1;
}

const char* to_string(SlitPixelFormat format) noexcept {
    switch (format) {
        case SlitPixelFormat::kMono8: return "mono8";
        case SlitPixelFormat::kRgb888: return "rgb888";
    }
    return "unknown";
}

const char* to_string(SpinDirection direction) noexcept {
    switch (direction) {
        case SpinDirection::kAuto: return "auto";
        case SpinDirection::kPositive: return "positive";
        case SpinDirection::kNegative: return "negative";
    }
    return "unknown";
}

const char* to_string(SlitScanError error) noexcept {
    switch (error) {
        case SlitScanError::kNone: return "ok";
        case SlitScanError::kBadGeometry: return "the panorama geometry is invalid";
        case SlitScanError::kNullFrame: return "the frame has no pixels or a stride smaller than a row";
        case SlitScanError::kSizeMismatch: return "the frame size differs from the panorama geometry";
        case SlitScanError::kFormatMismatch:
            return "the frame pixel format differs from the panorama geometry";
        case SlitScanError::kAngleNotFinite: return "the turntable angle is not finite";
        case SlitScanError::kAlreadyFinished: return "the scan is finished (reset() starts a new one)";
    }
    return "unknown error";
}

std::string check_geometry(const PanoramaGeometry& g) {
    if (g.columns_per_turn < 2 || g.columns_per_turn > kMaxColumns)
        return "columns_per_turn " + std::to_string(g.columns_per_turn) + " is out of range 2..65536";
    if (g.width_px == 0 || g.width_px > kMaxRows)
        return "width_px " + std::to_string(g.width_px) + " is out of range 1..16384";
    if (g.rows == 0 || g.rows > kMaxRows)
        return "rows " + std::to_string(g.rows) + " is out of range 1..16384";
    if (g.format != SlitPixelFormat::kMono8 && g.format != SlitPixelFormat::kRgb888)
        return "format is neither mono8 nor rgb888";
    if (g.slit_width_px < 1 || g.slit_width_px > kMaxSlitWidth)
        return "slit_width_px " + std::to_string(g.slit_width_px) + " is out of range 1..64";
    if (!std::isfinite(g.slit_x_px)) return "slit_x_px is not finite";
    const double half = 0.5 * (g.slit_width_px - 1);
    if (g.slit_x_px - half < 0.0 || g.slit_x_px + half > g.width_px - 1.0)
        return "slit_x_px " + std::to_string(g.slit_x_px) + " with slit_width_px " +
               std::to_string(g.slit_width_px) + " reaches outside the frame columns 0.." +
               std::to_string(g.width_px - 1);
    if (!(g.margin_deg >= 0.0 && g.margin_deg <= 360.0))
        return "margin_deg " + std::to_string(g.margin_deg) + " is out of range 0..360";
    if (!(g.max_gap_columns > 0.0) || !std::isfinite(g.max_gap_columns))
        return "max_gap_columns " + std::to_string(g.max_gap_columns) + " must be positive";
    if (g.direction != SpinDirection::kAuto && g.direction != SpinDirection::kPositive &&
        g.direction != SpinDirection::kNegative)
        return "direction is not auto, positive or negative";
    return {};
}

SlitScanAssembler::SlitScanAssembler(const PanoramaGeometry& geometry) : geometry_(geometry) {
    if (!check_geometry(geometry).empty()) return;
    ok_ = true;
    channels_ = channels_of(geometry.format);
    column_deg_ = 360.0 / geometry.columns_per_turn;
    // A hair under the margin so that rounding of margin_deg / column never
    // adds a column the margin does not cover.
    margin_columns_ = static_cast<std::uint32_t>(std::floor(geometry.margin_deg / column_deg_ + 1e-9));
    const std::size_t slit_values = std::size_t{geometry.rows} * channels_;
    pixels_.assign(slit_values * geometry.columns_per_turn, 0);
    mask_.assign(geometry.columns_per_turn, 0);
    slit_a_.assign(slit_values, 0.0F);
    slit_b_.assign(slit_values, 0.0F);
    previous_ = slit_a_.data();
    current_ = slit_b_.data();
    band_x0_.resize(geometry.slit_width_px);
    band_f_.resize(geometry.slit_width_px);
    const double half = 0.5 * (geometry.slit_width_px - 1);
    for (std::uint32_t i = 0; i < geometry.slit_width_px; ++i) {
        const double x = geometry.slit_x_px - half + i;
        int x0 = static_cast<int>(std::floor(x));
        double f = x - x0;
        // At the last column there is no right neighbour: x = width−1 exactly.
        if (x0 >= static_cast<int>(geometry.width_px) - 1) {
            x0 = static_cast<int>(geometry.width_px) - 1;
            f = 0.0;
        }
        band_x0_[i] = x0;
        band_f_[i] = static_cast<float>(f);
    }
    reset();
}

void SlitScanAssembler::reset() noexcept {
    std::fill(pixels_.begin(), pixels_.end(), std::uint8_t{0});
    std::fill(mask_.begin(), mask_.end(), std::uint8_t{0});
    have_previous_ = false;
    finished_ = false;
    complete_ = false;
    direction_ = static_cast<int>(geometry_.direction);
    first_deg_ = 0;
    previous_deg_ = 0;
    start_k_ = 0;
    stats_ = SlitScanStats{};
}

std::size_t SlitScanAssembler::buffer_bytes() const noexcept {
    return pixels_.capacity() + mask_.capacity() + (slit_a_.capacity() + slit_b_.capacity()) * sizeof(float) +
           band_x0_.capacity() * sizeof(int) + band_f_.capacity() * sizeof(float);
}

void SlitScanAssembler::extract(const SlitFrameView& frame, float* out) const noexcept {
    const std::uint32_t ch = channels_;
    const float scale = 1.0F / static_cast<float>(geometry_.slit_width_px);
    for (std::uint32_t y = 0; y < geometry_.rows; ++y) {
        const std::uint8_t* row = frame.data + std::size_t{y} * frame.stride_bytes;
        for (std::uint32_t c = 0; c < ch; ++c) {
            float sum = 0.0F;
            for (std::size_t i = 0; i < band_x0_.size(); ++i) {
                const std::size_t x0 = static_cast<std::size_t>(band_x0_[i]);
                const float f = band_f_[i];
                const float left = row[x0 * ch + c];
                // f == 0 exactly at the last column, whose right neighbour is not read.
                const float right = f > 0.0F ? row[(x0 + 1) * ch + c] : left;
                sum += left + f * (right - left);
            }
            out[std::size_t{y} * ch + c] = sum * scale;
        }
    }
}

void SlitScanAssembler::write_column(std::int64_t unwrapped_k, double weight_current) noexcept {
    const std::int64_t n = geometry_.columns_per_turn;
    const std::int64_t j = (unwrapped_k - start_k_) * direction_;  // columns of travel from the start
    if (j < 0 || j > n + margin_columns_) return;
    const std::uint32_t k = wrap(unwrapped_k, geometry_.columns_per_turn);
    const bool revisit = j >= n && mask_[k] != 0;
    // Cross-fade weight of the new pass: 1 at 360° (continuous with the
    // column before it, written at ~360° too), falling to 1/(M+1) at the
    // margin's end (continuous with the first pass's column after it).
    const float w_new =
        revisit ? static_cast<float>(n + margin_columns_ + 1 - j) / (margin_columns_ + 1) : 1.0F;
    const auto w = static_cast<float>(weight_current);
    const std::uint32_t ch = channels_;
    const std::size_t row_stride = std::size_t{geometry_.columns_per_turn} * ch;
    std::uint8_t* column = pixels_.data() + std::size_t{k} * ch;
    for (std::uint32_t y = 0; y < geometry_.rows; ++y) {
        std::uint8_t* px = column + y * row_stride;
        const float* a = previous_ + std::size_t{y} * ch;
        const float* b = current_ + std::size_t{y} * ch;
        for (std::uint32_t c = 0; c < ch; ++c) {
            const float v = a[c] + w * (b[c] - a[c]);
            px[c] = revisit ? to_byte(w_new * v + (1.0F - w_new) * px[c]) : to_byte(v);
        }
    }
    if (revisit) {
        ++stats_.columns_blended;
    } else if (mask_[k] == 0) {
        mask_[k] = 255;
        ++stats_.columns_filled;
    }
}

void SlitScanAssembler::write_columns(double p, double c, bool include_previous) noexcept {
    const double s = column_deg_;
    const double span = c - p;
    if (direction_ > 0) {
        // Columns with p < k·s <= c (p itself on the first step).
        const auto k_first =
            static_cast<std::int64_t>(include_previous ? std::ceil(p / s) : std::floor(p / s) + 1);
        const auto k_last = static_cast<std::int64_t>(std::floor(c / s));
        for (std::int64_t k = k_first; k <= k_last; ++k) write_column(k, (k * s - p) / span);
    } else {
        // Columns with c <= k·s < p, in the order the table reaches them.
        const auto k_first =
            static_cast<std::int64_t>(include_previous ? std::floor(p / s) : std::ceil(p / s) - 1);
        const auto k_last = static_cast<std::int64_t>(std::ceil(c / s));
        for (std::int64_t k = k_first; k >= k_last; --k) write_column(k, (k * s - p) / span);
    }
}

SlitScanError SlitScanAssembler::add_slit(const SlitFrameView& frame, double angle_deg) noexcept {
    if (!ok_) return SlitScanError::kBadGeometry;
    if (finished_) return SlitScanError::kAlreadyFinished;
    if (frame.format != geometry_.format) return SlitScanError::kFormatMismatch;
    if (frame.width_px != geometry_.width_px || frame.height_px != geometry_.rows)
        return SlitScanError::kSizeMismatch;
    if (frame.data == nullptr || frame.stride_bytes < std::size_t{frame.width_px} * channels_)
        return SlitScanError::kNullFrame;
    if (!std::isfinite(angle_deg)) return SlitScanError::kAngleNotFinite;

    if (!have_previous_) {
        extract(frame, current_);
        have_previous_ = true;
        first_deg_ = previous_deg_ = angle_deg;
        stats_.start_angle_deg = angle_deg;
        stats_.frames_used = 1;
        if (direction_ != 0) {
            start_k_ = static_cast<std::int64_t>(direction_ > 0 ? std::ceil(angle_deg / column_deg_)
                                                                : std::floor(angle_deg / column_deg_));
            // A first slit exactly on a column fills it (weight 1 on itself).
            if (static_cast<double>(start_k_) * column_deg_ == angle_deg) write_column(start_k_, 1.0);
        }
        std::swap(previous_, current_);
        return SlitScanError::kNone;
    }
    if (complete_) {
        ++stats_.frames_past_end;
        return SlitScanError::kNone;
    }
    bool first_step = false;
    if (direction_ == 0) {
        if (angle_deg == previous_deg_) {
            ++stats_.frames_not_advancing;
            return SlitScanError::kNone;
        }
        direction_ = angle_deg > previous_deg_ ? 1 : -1;
        stats_.direction = direction_ > 0 ? SpinDirection::kPositive : SpinDirection::kNegative;
        start_k_ = static_cast<std::int64_t>(direction_ > 0 ? std::ceil(first_deg_ / column_deg_)
                                                            : std::floor(first_deg_ / column_deg_));
        first_step = true;
    }
    const double step_deg = (angle_deg - previous_deg_) * direction_;
    if (!(step_deg > 0.0)) {
        ++stats_.frames_not_advancing;
        return SlitScanError::kNone;
    }
    extract(frame, current_);
    stats_.max_step_deg = std::max(stats_.max_step_deg, step_deg);
    if (step_deg > geometry_.max_gap_columns * column_deg_) {
        ++stats_.gaps_not_bridged;  // the columns in between stay as they are (void on the first pass)
    } else {
        write_columns(previous_deg_, angle_deg, first_step);
    }
    std::swap(previous_, current_);
    previous_deg_ = angle_deg;
    ++stats_.frames_used;
    stats_.travel_deg = (angle_deg - first_deg_) * direction_;
    if (stats_.travel_deg >= 360.0 + margin_columns_ * column_deg_ + column_deg_) complete_ = true;
    return SlitScanError::kNone;
}

SlitScanStats SlitScanAssembler::stats() const noexcept {
    SlitScanStats s = stats_;
    s.direction = direction_ > 0 ? SpinDirection::kPositive
                                 : (direction_ < 0 ? SpinDirection::kNegative : SpinDirection::kAuto);
    s.columns_void = ok_ ? geometry_.columns_per_turn - stats_.columns_filled : 0;
    return s;
}

PanoramaResult SlitScanAssembler::finish() noexcept {
    finished_ = true;
    PanoramaResult r;
    if (!ok_) return r;
    r.columns = geometry_.columns_per_turn;
    r.rows = geometry_.rows;
    r.channels = channels_;
    r.pixels = pixels_;
    r.column_mask = mask_;
    r.stats = stats();
    return r;
}

}  // namespace emask::firmware
