// Peripheral slit-scan panorama assembly (docs/firmware-slitscan.md).
//
// Every camera frame contributes one slit: the image column band at the
// turntable axis, tagged with the turntable angle at that frame's
// mid-exposure. The assembler resamples the slits onto a uniform angle grid:
// panorama column k holds the slit at turntable angle k·360°/N, linearly
// interpolated between the two slits whose angles bracket it (never by frame
// count or time). Rows are the camera's rows.
//
// Streaming and bounded: only the previous slit is kept. All memory (the
// panorama, its column mask and two slit buffers) is allocated at
// construction; add_slit() neither allocates nor blocks. The same code runs
// in emaskd (frames from the camera driver) and in `emask slitscan` (PNGs).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace emask::firmware {

enum class SlitPixelFormat : std::uint8_t {
    kMono8,   // 1 byte per pixel
    kRgb888,  // 3 bytes per pixel, R G B in memory order
};
std::uint32_t channels_of(SlitPixelFormat format) noexcept;  // 1 or 3
const char* to_string(SlitPixelFormat format) noexcept;      // "mono8", "rgb888"

// A non-owning, stride-aware view of one camera frame. The daemon wraps its
// driver's buffers, the CLI its decoded PNGs; nothing is copied but the slit.
struct SlitFrameView {
    const std::uint8_t* data = nullptr;  // top-left pixel
    std::uint32_t width_px = 0;
    std::uint32_t height_px = 0;
    std::size_t stride_bytes = 0;  // start of row y+1 minus start of row y, >= width * channels
    SlitPixelFormat format = SlitPixelFormat::kMono8;
};

// Which way the table turns, as the sign of the unwrapped angle's change.
enum class SpinDirection : std::int8_t {
    kAuto = 0,       // taken from the first slit whose angle differs from the first one
    kPositive = 1,   // angles increase (counter-clockwise seen from above)
    kNegative = -1,  // angles decrease
};
const char* to_string(SpinDirection direction) noexcept;  // "auto", "positive", "negative"

struct PanoramaGeometry {
    std::uint32_t columns_per_turn = 2048;  // N: panorama column k is at turntable angle k·360°/N
    std::uint32_t width_px = 0;             // camera frame width (every frame must match)
    std::uint32_t rows = 0;                 // camera frame height = panorama rows
    SlitPixelFormat format = SlitPixelFormat::kMono8;
    // Image column of the axis (the slit), sub-pixel: column x is sampled by
    // linear interpolation between pixel columns floor(x) and floor(x)+1.
    // (0,0) is the centre of the top-left pixel.
    double slit_x_px = 0;
    // Band width: the average of slit_width_px samples at slit_x_px + i − (w−1)/2,
    // i = 0..w−1 (1: the centre column only); 1..64. Every sample must lie
    // in [0, width−1].
    std::uint32_t slit_width_px = 1;
    // Capture past 360°: columns revisited within this margin are cross-faded
    // (see add_slit()); slits beyond 360° + margin_deg are not used. 0..360.
    double margin_deg = 10.0;
    // Largest step between two consecutive slits that is interpolated, in
    // panorama columns. Wider steps (dropped frames, stalls of the stream)
    // are not bridged: the columns in between stay void. > 0.
    double max_gap_columns = 3.0;
    SpinDirection direction = SpinDirection::kAuto;
};

// Empty if the geometry is usable, else one sentence naming the field that
// is wrong and the allowed range.
std::string check_geometry(const PanoramaGeometry& geometry);

enum class SlitScanError : std::uint8_t {
    kNone = 0,
    kBadGeometry,      // constructed from a geometry check_geometry() rejects
    kNullFrame,        // data is null or the stride is smaller than a row
    kSizeMismatch,     // width or height differs from the geometry
    kFormatMismatch,   // pixel format differs from the geometry
    kAngleNotFinite,   // NaN or infinite angle
    kAlreadyFinished,  // add_slit() after finish(); reset() to start a new scan
};
const char* to_string(SlitScanError error) noexcept;

struct SlitScanStats {
    std::uint32_t columns_filled = 0;   // mask set
    std::uint32_t columns_void = 0;     // no slit covered them
    std::uint32_t columns_blended = 0;  // revisited past 360° and cross-faded with the first pass
    std::uint64_t frames_used = 0;      // slits that advanced the scan (incl. the first)
    // Slits whose angle did not move forward from the last used slit
    // (jitter, a table standing still): dropped, the previous slit is kept.
    std::uint64_t frames_not_advancing = 0;
    std::uint64_t frames_past_end = 0;               // after 360° + margin was reached
    std::uint64_t gaps_not_bridged = 0;              // steps wider than max_gap_columns
    double max_step_deg = 0;                         // widest step between consecutive used slits
    double start_angle_deg = 0;                      // unwrapped angle of the first slit
    double travel_deg = 0;                           // |last used angle − first|
    SpinDirection direction = SpinDirection::kAuto;  // as resolved (kAuto: never moved)
};

// The result, valid until the assembler is reset or destroyed.
struct PanoramaResult {
    std::uint32_t columns = 0;   // N
    std::uint32_t rows = 0;      // camera rows
    std::uint32_t channels = 0;  // 1 or 3
    // rows × columns × channels, row-major, row y = camera row y, column k
    // = turntable angle k·360°/N. Void columns are 0.
    std::span<const std::uint8_t> pixels;
    std::span<const std::uint8_t> column_mask;  // columns entries: 255 filled, 0 void
    SlitScanStats stats;
};

class SlitScanAssembler {
public:
    // Allocates everything the scan needs. If check_geometry(geometry) is not
    // empty nothing is allocated, ok() is false and add_slit() returns
    // kBadGeometry.
    explicit SlitScanAssembler(const PanoramaGeometry& geometry);

    bool ok() const noexcept { return ok_; }
    const PanoramaGeometry& geometry() const noexcept { return geometry_; }

    // Adds one frame's slit at `angle_deg`, the unwrapped turntable angle at
    // the frame's mid-exposure. Every panorama column whose angle lies after
    // the previous used slit's angle and up to this one (in the spin
    // direction) gets the linear interpolation of the two slits. A column
    // met again after 360° of travel (within margin_deg) is cross-faded:
    // new·w + old·(1−w), w falling linearly from 1 at 360° to 1/(M+1) at
    // the margin's last column (M columns in the margin), so the seam is
    // continuous on both sides; if the first pass left it void it is simply
    // filled. Errors (the slit is not used, the state is unchanged):
    // kBadGeometry, kNullFrame, kSizeMismatch, kFormatMismatch,
    // kAngleNotFinite, kAlreadyFinished. Slits that do not advance, come
    // past the end or follow an unbridged gap are not errors: they are
    // counted in the stats. No allocation.
    SlitScanError add_slit(const SlitFrameView& frame, double angle_deg) noexcept;

    // Ends the scan and returns the panorama, its mask and the stats.
    // Idempotent. No allocation.
    PanoramaResult finish() noexcept;

    // Forgets the scan (panorama, mask, stats, previous slit) for a new one
    // with the same geometry. No allocation.
    void reset() noexcept;

    // Bytes held (panorama + mask + two slit buffers), fixed at construction.
    std::size_t buffer_bytes() const noexcept;

    // The stats so far (also valid before finish()).
    SlitScanStats stats() const noexcept;

private:
    void extract(const SlitFrameView& frame, float* out) const noexcept;
    void write_columns(double previous_deg, double current_deg, bool include_previous) noexcept;
    void write_column(std::int64_t unwrapped_k, double weight_current) noexcept;

    PanoramaGeometry geometry_;
    bool ok_ = false;
    std::uint32_t channels_ = 1;
    std::uint32_t margin_columns_ = 0;
    double column_deg_ = 0;
    std::vector<std::uint8_t> pixels_;
    std::vector<std::uint8_t> mask_;
    std::vector<int> band_x0_;   // per band sample: left pixel column
    std::vector<float> band_f_;  // and the weight of the one to its right
    std::vector<float> slit_a_;
    std::vector<float> slit_b_;
    float* previous_ = nullptr;
    float* current_ = nullptr;

    bool have_previous_ = false;
    bool finished_ = false;
    bool complete_ = false;  // 360° + margin reached
    int direction_ = 0;      // +1, −1, 0 unresolved
    double first_deg_ = 0;
    double previous_deg_ = 0;
    std::int64_t start_k_ = 0;  // unwrapped index of the first column of the scan
    SlitScanStats stats_;
};

}  // namespace emask::firmware
