// SlitScanAssembler on synthetic frames whose slit encodes its own angle:
// column k must hold exactly the value of turntable angle k·360/N.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <vector>

#include "emask/firmware/slitscan.hpp"

// Counts heap allocations while armed, to prove add_slit() makes none.
namespace {
std::atomic<bool> g_count_allocations{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
    if (g_count_allocations.load()) g_allocations.fetch_add(1);
    if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace emask::firmware {
namespace {

double fmod_pos(double a, double m) {
    const double r = std::fmod(a, m);
    return r < 0 ? r + m : r;
}

// The slit's test pattern: exact integers when angle_deg is a multiple of 0.2°.
// Row 0 and row 1 are 40°-period ramps of 5 DN per degree, half a period
// apart, so every angle is on a linear stretch of one of them.
double ramp0(double a) { return 20.0 + 5.0 * fmod_pos(a, 40.0); }
double ramp1(double a) { return 20.0 + 5.0 * fmod_pos(a + 20.0, 40.0); }

struct Frame {
    std::vector<std::uint8_t> pixels;
    SlitFrameView view;
};

// A width × height frame: pixel (x, y, c) = value(x, y, c).
Frame make_frame(std::uint32_t width, std::uint32_t height, SlitPixelFormat format,
                 const std::function<double(std::uint32_t, std::uint32_t, std::uint32_t)>& value,
                 std::size_t padding = 5) {
    Frame f;
    const std::uint32_t ch = channels_of(format);
    const std::size_t stride = std::size_t{width} * ch + padding;
    f.pixels.assign(stride * height, 0xEE);
    for (std::uint32_t y = 0; y < height; ++y)
        for (std::uint32_t x = 0; x < width; ++x)
            for (std::uint32_t c = 0; c < ch; ++c)
                f.pixels[y * stride + x * ch + c] =
                    static_cast<std::uint8_t>(std::lround(std::clamp(value(x, y, c), 0.0, 255.0)));
    f.view = {f.pixels.data(), width, height, stride, format};
    return f;
}

constexpr std::uint32_t kWidth = 9;
constexpr std::uint32_t kSlitX = 4;

// The slit column carries the ramps (mono: rows 0/1; RGB: channels R/G of
// row 0); every other column carries their complement, so sampling the
// wrong column shows.
Frame angle_frame(double a, SlitPixelFormat format) {
    return make_frame(kWidth, 2, format, [&](std::uint32_t x, std::uint32_t y, std::uint32_t c) {
        double v = 0;
        if (format == SlitPixelFormat::kMono8) {
            v = y == 0 ? ramp0(a) : ramp1(a);
        } else {
            v = c == 0 ? ramp0(a) : (c == 1 ? ramp1(a) : 250.0 - ramp0(a) + 10.0 * y);
        }
        return x == kSlitX ? v : 255.0 - v;
    });
}

PanoramaGeometry small_geometry(SlitPixelFormat format, std::uint32_t columns = 2048) {
    PanoramaGeometry g;
    g.columns_per_turn = columns;
    g.width_px = kWidth;
    g.rows = 2;
    g.format = format;
    g.slit_x_px = kSlitX;
    g.margin_deg = 0;
    g.max_gap_columns = 8;  // steps here go up to 1°, 5.7 columns
    return g;
}

// Irregular steps of 0.4..1.0° (multiples of 0.2° so the pattern is exact).
std::vector<double> rippled_angles(int start_fifths, int direction, double travel_deg) {
    static constexpr int kSteps[] = {3, 4, 5, 2, 4, 3, 5, 2};
    std::vector<double> a;
    int m = start_fifths;
    for (int i = 0; std::abs(m - start_fifths) / 5.0 <= travel_deg; ++i) {
        a.push_back(m / 5.0);
        m += direction * kSteps[i % 8];
    }
    return a;
}

// Checks every column against the value of its own angle; returns how many.
int expect_columns_hold_their_angle(const PanoramaResult& r, SlitPixelFormat format, double tolerance) {
    int checked = 0;
    for (std::uint32_t k = 0; k < r.columns; ++k) {
        const double theta = k * 360.0 / r.columns;
        // The ramp away from its 40° wrap (steps are at most 1°).
        const bool use0 = fmod_pos(theta, 40.0) >= 1.5 && fmod_pos(theta, 40.0) <= 38.5;
        const double expected = use0 ? ramp0(theta) : ramp1(theta);
        const std::size_t idx = format == SlitPixelFormat::kMono8
                                    ? (use0 ? 0 : 1) * std::size_t{r.columns} + k
                                    : std::size_t{k} * 3 + (use0 ? 0 : 1);
        const double got = r.pixels[idx];
        EXPECT_GE(got, expected - tolerance) << "column " << k;
        EXPECT_LE(got, expected + tolerance) << "column " << k;
        EXPECT_EQ(r.column_mask[k], 255) << "column " << k;
        ++checked;
    }
    return checked;
}

struct Case {
    SlitPixelFormat format;
    SpinDirection direction;
};

class Interpolation : public ::testing::TestWithParam<Case> {};

TEST_P(Interpolation, ColumnKHoldsTheSlitAtAngleKTimes360OverN) {
    const Case c = GetParam();
    PanoramaGeometry g = small_geometry(c.format);
    g.direction = c.direction;
    SlitScanAssembler a(g);
    ASSERT_TRUE(a.ok());
    const int dir = c.direction == SpinDirection::kNegative ? -1 : 1;
    // Start off-grid (100.2° positive, 50° negative), turn a bit more than once.
    const auto angles = rippled_angles(dir > 0 ? 501 : 250, dir, 361.5);
    for (const double angle : angles) {
        const Frame f = angle_frame(angle, c.format);
        ASSERT_EQ(a.add_slit(f.view, angle), SlitScanError::kNone);
    }
    const PanoramaResult r = a.finish();
    ASSERT_EQ(r.columns, 2048U);
    ASSERT_EQ(r.channels, channels_of(c.format));
    // Only the output's own rounding (0.5 DN) remains; the nearest slit
    // would be off by up to 2.5 DN with these steps.
    EXPECT_EQ(expect_columns_hold_their_angle(r, c.format, 0.5 + 1e-3), 2048);
    EXPECT_EQ(r.stats.columns_filled, 2048U);
    EXPECT_EQ(r.stats.columns_void, 0U);
    EXPECT_EQ(r.stats.frames_used + r.stats.frames_past_end, angles.size());
    EXPECT_LE(r.stats.frames_past_end, 3U);
    EXPECT_EQ(r.stats.gaps_not_bridged, 0U);
    EXPECT_EQ(r.stats.direction, dir > 0 ? SpinDirection::kPositive : SpinDirection::kNegative);
    EXPECT_NEAR(r.stats.max_step_deg, 1.0, 1e-9);
    EXPECT_NEAR(r.stats.start_angle_deg, angles.front(), 1e-12);
}

std::string case_name(const ::testing::TestParamInfo<Case>& param) {
    return std::string(to_string(param.param.format)) + "_" + to_string(param.param.direction);
}

INSTANTIATE_TEST_SUITE_P(FormatsAndDirections, Interpolation,
                         ::testing::Values(Case{SlitPixelFormat::kMono8, SpinDirection::kPositive},
                                           Case{SlitPixelFormat::kMono8, SpinDirection::kNegative},
                                           Case{SlitPixelFormat::kMono8, SpinDirection::kAuto},
                                           Case{SlitPixelFormat::kRgb888, SpinDirection::kPositive},
                                           Case{SlitPixelFormat::kRgb888, SpinDirection::kNegative}),
                         case_name);

TEST(SlitScan, RgbThirdChannelIsCarriedToo) {
    SlitScanAssembler a(small_geometry(SlitPixelFormat::kRgb888, 360));
    for (const double angle : rippled_angles(0, 1, 361))
        a.add_slit(angle_frame(angle, SlitPixelFormat::kRgb888).view, angle);
    const PanoramaResult r = a.finish();
    // Blue = 250 − red + 10·row: row 1's blue is row 0's + 10.
    for (std::uint32_t k = 5; k < 360; k += 7) {
        if (fmod_pos(k, 40.0) < 1.5 || fmod_pos(k, 40.0) > 38.5) continue;
        const double blue0 = r.pixels[k * 3 + 2];
        const double blue1 = r.pixels[(360 + k) * 3 + 2];
        EXPECT_NEAR(blue0, 250.0 - ramp0(k), 0.51) << k;
        EXPECT_NEAR(blue1, blue0 + 10.0, 1.01) << k;
    }
}

TEST(SlitScan, DroppedFramesLeaveVoidColumnsInTheMask) {
    SlitScanAssembler a(small_geometry(SlitPixelFormat::kMono8));
    double before = 0, after = 0;
    bool in_gap = false;
    for (const double angle : rippled_angles(0, 1, 361)) {
        if (angle > 180.0 && angle < 185.0) {  // ~5°, 28 columns, of frames lost
            in_gap = true;
            continue;
        }
        if (!in_gap) before = angle;
        if (in_gap && after == 0) after = angle;
        a.add_slit(angle_frame(angle, SlitPixelFormat::kMono8).view, angle);
    }
    const PanoramaResult r = a.finish();
    const double s = 360.0 / 2048;
    std::uint32_t expected_void = 0;
    for (std::uint32_t k = 0; k < 2048; ++k) {
        const bool in = k * s > before && k * s <= after;
        expected_void += in ? 1 : 0;
        EXPECT_EQ(r.column_mask[k], in ? 0 : 255) << k;
        if (in) {
            EXPECT_EQ(r.pixels[k], 0) << k;
        }
    }
    EXPECT_GE(expected_void, 25U);
    EXPECT_LE(expected_void, 34U);
    EXPECT_EQ(r.stats.columns_void, expected_void);
    EXPECT_EQ(r.stats.columns_filled, 2048U - expected_void);
    EXPECT_EQ(r.stats.gaps_not_bridged, 1U);
    EXPECT_NEAR(r.stats.max_step_deg, after - before, 1e-9);
}

TEST(SlitScan, StepJustWithinTheMaxGapIsBridgedJustBeyondIsNot) {
    PanoramaGeometry g = small_geometry(SlitPixelFormat::kMono8, 360);  // 1° columns
    g.max_gap_columns = 3;
    SlitScanAssembler a(g);
    const auto f = angle_frame(0, SlitPixelFormat::kMono8);
    a.add_slit(f.view, 0.5);
    a.add_slit(f.view, 3.49);  // 2.99 columns: bridged, fills 1, 2, 3
    a.add_slit(f.view, 6.5);   // 3.01 columns: not bridged, 4, 5, 6 void
    a.add_slit(f.view, 7.5);   // fills 7
    const PanoramaResult r = a.finish();
    for (std::uint32_t k = 0; k < 10; ++k) {
        const bool filled = (k >= 1 && k <= 3) || k == 7;
        EXPECT_EQ(r.column_mask[k], filled ? 255 : 0) << k;
    }
    EXPECT_EQ(r.stats.columns_filled, 4U);
    EXPECT_EQ(r.stats.gaps_not_bridged, 1U);
}

TEST(SlitScan, BackwardJitterIsIgnoredAndCounted) {
    const auto angles = rippled_angles(3, 1, 361);
    SlitScanAssembler clean(small_geometry(SlitPixelFormat::kMono8));
    SlitScanAssembler jittery(small_geometry(SlitPixelFormat::kMono8));
    const Frame garbage =
        make_frame(kWidth, 2, SlitPixelFormat::kMono8, [](auto, auto, auto) { return 3.0; });
    for (std::size_t i = 0; i < angles.size(); ++i) {
        const Frame f = angle_frame(angles[i], SlitPixelFormat::kMono8);
        clean.add_slit(f.view, angles[i]);
        jittery.add_slit(f.view, angles[i]);
        if (i == 100) jittery.add_slit(garbage.view, angles[i] - 0.1);  // behind: must be dropped
        if (i == 200) jittery.add_slit(garbage.view, angles[i]);        // standing still: dropped
    }
    const PanoramaResult a = clean.finish();
    const PanoramaResult b = jittery.finish();
    EXPECT_TRUE(std::equal(a.pixels.begin(), a.pixels.end(), b.pixels.begin(), b.pixels.end()));
    EXPECT_EQ(b.stats.frames_not_advancing, 2U);
    EXPECT_EQ(a.stats.frames_not_advancing, 0U);
    EXPECT_EQ(b.stats.frames_used, a.stats.frames_used);
}

TEST(SlitScan, AutoDirectionWaitsForTheTableToMove) {
    PanoramaGeometry g = small_geometry(SlitPixelFormat::kMono8, 360);
    SlitScanAssembler a(g);
    const auto f = angle_frame(0, SlitPixelFormat::kMono8);
    a.add_slit(f.view, 10.0);
    a.add_slit(f.view, 10.0);
    EXPECT_EQ(a.stats().direction, SpinDirection::kAuto);
    a.add_slit(f.view, 9.5);
    a.add_slit(f.view, 9.7);  // backwards for a negative table
    a.add_slit(f.view, 8.0);
    const SlitScanStats s = a.stats();
    EXPECT_EQ(s.direction, SpinDirection::kNegative);
    EXPECT_EQ(s.frames_not_advancing, 2U);
    EXPECT_EQ(s.frames_used, 3U);
    EXPECT_EQ(s.columns_filled, 3U);  // 10 (the first slit is on the grid), 9 and 8
    const PanoramaResult r = a.finish();
    EXPECT_EQ(r.column_mask[10], 255);
    EXPECT_EQ(r.column_mask[9], 255);
    EXPECT_EQ(r.column_mask[8], 255);
    EXPECT_EQ(r.column_mask[11], 0);
    EXPECT_EQ(r.column_mask[7], 0);
}

// The subject brightens by 0.1 DN per degree of travel (e.g. a light
// warming up): one pass would leave a 36 DN step at the seam; the margin's
// cross-fade spreads it over the margin.
TEST(SlitScan, MarginCrossFadeKeepsTheSeamContinuous) {
    PanoramaGeometry g = small_geometry(SlitPixelFormat::kMono8, 360);
    g.margin_deg = 20;
    g.rows = 1;
    SlitScanAssembler a(g);
    const double start = 90.25;
    for (double t = 0; t <= 400; t += 0.5) {
        const Frame f =
            make_frame(kWidth, 1, SlitPixelFormat::kMono8, [&](auto, auto, auto) { return 40.0 + 0.1 * t; });
        a.add_slit(f.view, start + t);
    }
    const PanoramaResult r = a.finish();
    EXPECT_EQ(r.stats.columns_void, 0U);
    EXPECT_EQ(r.stats.columns_blended, 21U);  // columns 91..111 met again at 360°..380° of travel
    EXPECT_GT(r.stats.frames_past_end, 0U);
    double max_jump = 0;
    for (std::uint32_t k = 0; k < 360; ++k)
        max_jump = std::max(max_jump, std::abs(double(r.pixels[(k + 1) % 360]) - r.pixels[k]));
    // 36 DN over 21 blended columns: ≤ 36/21 + 0.1 + rounding.
    EXPECT_GT(max_jump, 1.0);
    EXPECT_LE(max_jump, 36.0 / 21 + 0.1 + 1.0);
    // The first revisited column is the new pass (travel 360.75°), the last
    // of the margin mostly the first pass (travel 20.75°) with 1/21 of the new.
    EXPECT_NEAR(r.pixels[91], 40.0 + 0.1 * 360.75, 0.51);
    EXPECT_NEAR(r.pixels[111], (40.0 + 0.1 * 20.75) * 20 / 21 + (40.0 + 0.1 * 380.75) / 21, 1.01);
    EXPECT_NEAR(r.pixels[112], 40.0 + 0.1 * 21.75, 0.51);  // first pass only
}

TEST(SlitScan, SlitsPastTheMarginAreNotUsed) {
    PanoramaGeometry g = small_geometry(SlitPixelFormat::kMono8, 360);
    g.margin_deg = 5;
    SlitScanAssembler a(g);
    const auto f = angle_frame(0, SlitPixelFormat::kMono8);
    for (double t = 0; t <= 366.0; t += 0.5) a.add_slit(f.view, t);
    const auto before = a.stats();
    const Frame other = make_frame(kWidth, 2, SlitPixelFormat::kMono8, [](auto, auto, auto) { return 1.0; });
    for (double t = 366.5; t <= 400.0; t += 0.5) EXPECT_EQ(a.add_slit(other.view, t), SlitScanError::kNone);
    const PanoramaResult r = a.finish();
    EXPECT_EQ(r.stats.frames_used, before.frames_used);
    EXPECT_EQ(r.stats.frames_past_end, before.frames_past_end + 68);
    for (std::uint32_t k = 0; k < 360; ++k) EXPECT_NE(r.pixels[k], 1) << k;
}

TEST(SlitScan, SubPixelSlitAndBandAverage) {
    // Pixel value 2·x² per column: not linear, so band and centre differ.
    const auto value = [](std::uint32_t x, std::uint32_t, std::uint32_t) { return 2.0 * x * x; };
    const Frame f = make_frame(kWidth, 1, SlitPixelFormat::kMono8, value);
    const auto lerp = [](double x) {
        const double x0 = std::floor(x);
        return 2 * x0 * x0 + (x - x0) * (2 * (x0 + 1) * (x0 + 1) - 2 * x0 * x0);
    };
    struct Probe {
        double x;
        std::uint32_t width;
        double expected;
    };
    for (const Probe p :
         {Probe{3.3, 1, lerp(3.3)}, Probe{3.3, 3, (lerp(2.3) + lerp(3.3) + lerp(4.3)) / 3},
          Probe{8.0, 1, 128.0}, Probe{0.0, 1, 0.0}, Probe{1.5, 2, (lerp(1.0) + lerp(2.0)) / 2}}) {
        PanoramaGeometry g = small_geometry(SlitPixelFormat::kMono8, 360);
        g.rows = 1;
        g.slit_x_px = p.x;
        g.slit_width_px = p.width;
        SlitScanAssembler a(g);
        ASSERT_TRUE(a.ok()) << check_geometry(g);
        a.add_slit(f.view, 0.0);
        a.add_slit(f.view, 1.0);
        const PanoramaResult r = a.finish();
        EXPECT_EQ(r.stats.columns_filled, 2U);
        EXPECT_EQ(r.pixels[1], std::lround(p.expected)) << p.x << " width " << p.width;
    }
    EXPECT_NE(std::lround(lerp(3.3)), std::lround((lerp(2.3) + lerp(3.3) + lerp(4.3)) / 3));
}

TEST(SlitScan, BufferBytesAreFixedAndAddSlitDoesNotAllocate) {
    PanoramaGeometry g = small_geometry(SlitPixelFormat::kRgb888);
    g.margin_deg = 10;
    SlitScanAssembler a(g);
    const std::size_t expected =
        2048 * 2 * 3 + 2048 + 2 * (2 * 3) * sizeof(float) + sizeof(int) + sizeof(float);
    EXPECT_EQ(a.buffer_bytes(), expected);
    std::vector<Frame> frames;
    const auto angles = rippled_angles(0, 1, 700);  // two turns: includes the margin and past the end
    for (std::size_t i = 0; i < 8; ++i) frames.push_back(angle_frame(angles[i], SlitPixelFormat::kRgb888));
    g_allocations = 0;
    g_count_allocations = true;
    for (int scan = 0; scan < 2; ++scan) {
        for (std::size_t i = 0; i < angles.size(); ++i) a.add_slit(frames[i % 8].view, angles[i]);
        (void)a.finish();
        a.reset();
    }
    g_count_allocations = false;
    EXPECT_EQ(g_allocations.load(), 0);
    EXPECT_EQ(a.buffer_bytes(), expected);
    // The counter works: a vector allocates.
    g_count_allocations = true;
    std::vector<int> probe(10);
    g_count_allocations = false;
    EXPECT_EQ(g_allocations.load(), 1);
}

TEST(SlitScan, ResetStartsAFreshScan) {
    SlitScanAssembler a(small_geometry(SlitPixelFormat::kMono8, 360));
    const auto f = angle_frame(7, SlitPixelFormat::kMono8);
    for (double t = 0; t < 50; t += 0.5) a.add_slit(f.view, t);
    EXPECT_GT(a.finish().stats.columns_filled, 40U);
    a.reset();
    const PanoramaResult r = a.finish();
    EXPECT_EQ(r.stats.columns_filled, 0U);
    EXPECT_EQ(r.stats.frames_used, 0U);
    for (const std::uint8_t m : r.column_mask) EXPECT_EQ(m, 0);
}

TEST(SlitScan, GeometryErrorsNameTheField) {
    const auto why = [](auto change) {
        PanoramaGeometry g = small_geometry(SlitPixelFormat::kMono8);
        change(g);
        return check_geometry(g);
    };
    EXPECT_EQ(why([](PanoramaGeometry&) {}), "");
    EXPECT_NE(why([](PanoramaGeometry& g) { g.columns_per_turn = 1; }).find("columns_per_turn"),
              std::string::npos);
    EXPECT_NE(why([](PanoramaGeometry& g) { g.rows = 0; }).find("rows"), std::string::npos);
    EXPECT_NE(why([](PanoramaGeometry& g) { g.width_px = 0; }).find("width_px"), std::string::npos);
    EXPECT_NE(why([](PanoramaGeometry& g) { g.slit_x_px = 8.01; }).find("slit_x_px"), std::string::npos);
    EXPECT_NE(why([](PanoramaGeometry& g) { g.slit_x_px = -0.01; }).find("slit_x_px"), std::string::npos);
    EXPECT_EQ(why([](PanoramaGeometry& g) { g.slit_x_px = 8.0; }), "");
    EXPECT_NE(why([](PanoramaGeometry& g) {
                  g.slit_x_px = 7.5;
                  g.slit_width_px = 3;
              }).find("slit_width_px"),
              std::string::npos);
    EXPECT_NE(why([](PanoramaGeometry& g) { g.slit_width_px = 0; }).find("slit_width_px"), std::string::npos);
    EXPECT_NE(why([](PanoramaGeometry& g) { g.slit_x_px = NAN; }).find("slit_x_px"), std::string::npos);
    EXPECT_NE(why([](PanoramaGeometry& g) { g.margin_deg = -1; }).find("margin_deg"), std::string::npos);
    EXPECT_NE(why([](PanoramaGeometry& g) { g.margin_deg = 361; }).find("margin_deg"), std::string::npos);
    EXPECT_NE(why([](PanoramaGeometry& g) { g.max_gap_columns = 0; }).find("max_gap_columns"),
              std::string::npos);

    PanoramaGeometry bad = small_geometry(SlitPixelFormat::kMono8);
    bad.rows = 0;
    SlitScanAssembler a(bad);
    EXPECT_FALSE(a.ok());
    EXPECT_EQ(a.buffer_bytes(), 0U);
    EXPECT_EQ(a.add_slit(angle_frame(0, SlitPixelFormat::kMono8).view, 0), SlitScanError::kBadGeometry);
    EXPECT_EQ(a.finish().pixels.size(), 0U);
}

TEST(SlitScan, BadFramesAreRejectedWithoutChangingTheScan) {
    SlitScanAssembler a(small_geometry(SlitPixelFormat::kMono8));
    Frame f = angle_frame(0, SlitPixelFormat::kMono8);
    ASSERT_EQ(a.add_slit(f.view, 0.0), SlitScanError::kNone);
    EXPECT_EQ(a.add_slit(angle_frame(0, SlitPixelFormat::kRgb888).view, 1.0), SlitScanError::kFormatMismatch);
    SlitFrameView v = f.view;
    v.width_px = kWidth + 1;
    EXPECT_EQ(a.add_slit(v, 1.0), SlitScanError::kSizeMismatch);
    v = f.view;
    v.height_px = 3;
    EXPECT_EQ(a.add_slit(v, 1.0), SlitScanError::kSizeMismatch);
    v = f.view;
    v.data = nullptr;
    EXPECT_EQ(a.add_slit(v, 1.0), SlitScanError::kNullFrame);
    v = f.view;
    v.stride_bytes = kWidth - 1;
    EXPECT_EQ(a.add_slit(v, 1.0), SlitScanError::kNullFrame);
    EXPECT_EQ(a.add_slit(f.view, NAN), SlitScanError::kAngleNotFinite);
    EXPECT_EQ(a.add_slit(f.view, INFINITY), SlitScanError::kAngleNotFinite);
    EXPECT_EQ(a.stats().frames_used, 1U);
    EXPECT_EQ(a.stats().columns_filled, 0U);  // auto direction: the first slit waits for the second
    EXPECT_EQ(a.add_slit(f.view, 1.0), SlitScanError::kNone);
    EXPECT_EQ(a.stats().columns_filled, 6U);  // 0° .. 0.88°
    (void)a.finish();
    EXPECT_EQ(a.add_slit(f.view, 2.0), SlitScanError::kAlreadyFinished);
    EXPECT_STREQ(to_string(SlitScanError::kSizeMismatch),
                 "the frame size differs from the panorama geometry");
}

}  // namespace
}  // namespace emask::firmware
