// The per-frame loop: predict, measure, validate, resolve conflicts, reacquire.
#include "emask/tracker/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "association.hpp"
#include "centroid.hpp"
#include "detector.hpp"
#include "peak_search.hpp"
#include "phase_correction.hpp"
#include "seeds.hpp"
#include "track_state.hpp"

namespace emask::tracker {

using detail::CentroidParams;
using detail::CentroidResult;
using detail::Measurement;
using detail::Point;
using detail::TrackState;

namespace {
double distance(double dx, double dy) noexcept { return std::sqrt(dx * dx + dy * dy); }
constexpr double kLevelSmoothing = 0.2;  // weight of the new frame in the running level and width
// The ring noise (a median of absolute residuals) is re-measured for each spot
// every this many frames, staggered over the spots; in between the running
// value gives the SNR. The plane itself is fitted every frame.
constexpr std::uint32_t kNoiseEveryFrames = 32;
// Likewise the background plane is refitted every this many frames and
// averaged with the running one: ambient light on a face changes slowly, the
// Gaussian-weighted centroid is insensitive to a level error, and averaging
// cuts the noise of the fitted gradient (which does bias it).
constexpr std::uint32_t kBackgroundEveryFrames = 16;
constexpr double kBackgroundSmoothing = 0.5;
}  // namespace

struct Tracker::Impl {
    TrackerConfig config;
    std::vector<Spot> spots;
    std::vector<TrackState> states;
    std::vector<Measurement> meas;
    std::vector<std::uint8_t> merged;
    std::vector<Point> claimed;
    std::vector<std::uint32_t> order;  // spot indices sorted by measured x (for the pair sweeps)
    std::uint32_t frame_counter = 0;
    std::vector<detail::Detection> detections;
    detail::Detector detector;
    detail::PhaseCorrection phase;
    DetectionStats stats;

    explicit Impl(const TrackerConfig& c) : config(c) {
        config.max_spots = std::max<std::size_t>(config.max_spots, 1);
        spots.reserve(config.max_spots);
        states.reserve(config.max_spots);
        meas.resize(config.max_spots);
        merged.resize(config.max_spots);
        claimed.reserve(config.max_spots);
        order.reserve(config.max_spots);
        detections.resize(config.max_spots);
        phase.build(config.weight_sigma_factor, config.min_weight_sigma_px);
    }

    CentroidParams params(std::size_t i, bool acquiring) const noexcept {
        const TrackState& st = states[i];
        CentroidParams cp;
        cp.fixed_radius_px = config.window_radius_px;
        cp.min_radius_px = config.min_window_radius_px;
        cp.max_radius_px = config.max_window_radius_px;
        cp.weight_factor = config.weight_sigma_factor;
        cp.min_weight_sigma_px = config.min_weight_sigma_px;
        cp.epsilon_px = config.epsilon_px;
        cp.max_iterations = config.max_iterations;
        const std::uint32_t turn = frame_counter + static_cast<std::uint32_t>(i);
        const bool refit = acquiring || !st.background.valid || turn % kBackgroundEveryFrames == 0;
        cp.want_noise = refit && (acquiring || !(st.noise_dn > 0) || turn % kNoiseEveryFrames == 0);
        cp.noise_dn = st.noise_dn;
        cp.background = refit ? nullptr : &st.background;
        if (acquiring || !(st.sigma_px > 0)) {
            const double sigma = st.sigma_px > 0 ? st.sigma_px : config.initial_spot_sigma_px;
            cp.weight_sigma_px = config.weight_sigma_factor * sigma;
            cp.adapt_weight = true;
            cp.max_iterations = std::max(config.max_iterations, 20);
            cp.max_travel_px = std::max(config.search_radius_px, config.reacquire_radius_px) + 2.0;
        } else {
            cp.weight_sigma_px = config.weight_sigma_factor * st.sigma_px;
            cp.adapt_weight = false;
            cp.max_travel_px = config.max_shift_px;
        }
        return cp;
    }

    template <typename Pixel>
    CentroidResult measure(const ImageView<Pixel>& frame, double x, double y,
                           const CentroidParams& cp) const noexcept {
        CentroidResult c = detail::measure_centroid(frame, x, y, cp);
        if (c.ok && config.correct_pixel_phase && !c.clipped) phase.apply(c);
        return c;
    }

    void mark_lost(std::size_t i) noexcept {
        Spot& sp = spots[i];
        TrackState& st = states[i];
        sp.state = SpotState::kLost;
        sp.flags = merged[i] ? spot_flags::kMerged : 0;
        sp.intensity = 0;
        sp.snr = 0;
        sp.iterations = 0;
        ++sp.frames_lost;
        st.found_last = false;
        st.vx_px = st.vy_px = 0;
    }

    void accept(std::size_t i, const Measurement& m) noexcept {
        Spot& sp = spots[i];
        TrackState& st = states[i];
        const CentroidResult& c = m.c;
        if (st.found_last) {
            st.vx_px = c.x_px - sp.x_px;
            st.vy_px = c.y_px - sp.y_px;
        } else {
            st.vx_px = st.vy_px = 0;
        }
        sp.state = sp.frames_lost > 0 ? SpotState::kReacquired : SpotState::kTracked;
        sp.flags = static_cast<std::uint8_t>((c.clipped ? spot_flags::kNearEdge : 0) |
                                             (merged[i] ? spot_flags::kMerged : 0));
        sp.x_px = c.x_px;
        sp.y_px = c.y_px;
        sp.intensity = c.intensity;
        sp.background = c.background.at(c.x_px, c.y_px);
        sp.size_px = c.size_px;
        sp.roundness = c.roundness;
        sp.iterations = static_cast<std::uint8_t>(std::min(c.iterations, 255));
        sp.snr = c.snr;
        sp.frames_lost = 0;
        ++sp.frames_seen;
        // A merged spot's light is not this id's alone: keep the history clean.
        if (!merged[i]) {
            st.level =
                st.level > 0 ? (1 - kLevelSmoothing) * st.level + kLevelSmoothing * c.intensity : c.intensity;
            if (c.sigma_px > 0 && !c.clipped)
                st.sigma_px = st.sigma_px > 0
                                  ? (1 - kLevelSmoothing) * st.sigma_px + kLevelSmoothing * c.sigma_px
                                  : c.sigma_px;
        }
        if (c.background_fitted && c.background.valid) {
            if (st.background.valid && st.found_last) {
                // Average with the running plane, re-referenced to the new centre.
                detail::PlaneBackground b = c.background;
                const double a = kBackgroundSmoothing;
                b.level = a * b.level + (1 - a) * st.background.at(b.cx, b.cy);
                b.gx = a * b.gx + (1 - a) * st.background.gx;
                b.gy = a * b.gy + (1 - a) * st.background.gy;
                st.background = b;
            } else {
                st.background = c.background;
            }
        }
        if (c.background.noise > 0 && (c.background_fitted || !st.background.valid))
            st.noise_dn = st.noise_dn > 0
                              ? (1 - kLevelSmoothing) * st.noise_dn + kLevelSmoothing * c.background.noise
                              : c.background.noise;
        st.pending = false;
        st.found_last = true;
    }

    double sigma_of(std::size_t i) const noexcept {
        const double s = states[i].sigma_px;
        return s > 0 ? s : config.initial_spot_sigma_px;
    }

    // A fresh camera frame is not in the cache, and a window's rows are a
    // frame stride apart, which hardware prefetchers do not follow. Asking for
    // every window's rows up front lets the misses overlap.
    template <typename Pixel>
    void prefetch_windows(const ImageView<Pixel>& frame, std::size_t n) const noexcept {
        for (std::size_t i = 0; i < n; ++i) {
            const Spot& sp = spots[i];
            if (sp.state == SpotState::kLost) continue;
            const double s = config.weight_sigma_factor * sigma_of(i);
            const int r =
                config.window_radius_px > 0 ? config.window_radius_px : static_cast<int>(std::ceil(3.0 * s));
            const int cx = static_cast<int>(
                std::lround(std::clamp(sp.x_px + states[i].vx_px, 0.0, frame.width() - 1.0)));
            const int cy = static_cast<int>(
                std::lround(std::clamp(sp.y_px + states[i].vy_px, 0.0, frame.height() - 1.0)));
            const int y0 = std::max(cy - r - 1, 0);
            const int y1 = std::min(cy + r + 1, frame.height() - 1);
            const int x0 = std::max(cx - r - 1, 0);
            const int x1 = std::min(cx + r + 1, frame.width() - 1);
            for (int y = y0; y <= y1; ++y) {
                const Pixel* row = frame.row(y);
                __builtin_prefetch(row + x0);
                __builtin_prefetch(row + x1);
            }
        }
    }

    // Phase 1: ids that were tracked (or are fresh seeds) measure at their prediction.
    template <typename Pixel>
    void measure_predicted(const ImageView<Pixel>& frame, std::size_t i) noexcept {
        Measurement& m = meas[i];
        const Spot& sp = spots[i];
        const TrackState& st = states[i];
        m.pred_x_px = sp.x_px + (st.found_last ? st.vx_px : 0.0);
        m.pred_y_px = sp.y_px + (st.found_last ? st.vy_px : 0.0);
        const bool acquiring = st.pending;
        const double max_shift = acquiring ? config.search_radius_px + 2.0 : config.max_shift_px;
        double start_x = m.pred_x_px, start_y = m.pred_y_px;
        if (acquiring) {
            // An operator's seed is on or near its spot: climb to that spot's
            // peak (not to a brighter neighbour), then measure there.
            const detail::Peak pk = detail::climb_to_peak(
                frame, start_x, start_y, static_cast<int>(std::ceil(config.search_radius_px)));
            if (pk.found) {
                start_x = pk.x;
                start_y = pk.y;
            }
        }
        CentroidResult c = measure(frame, start_x, start_y, params(i, acquiring));
        if (detail::validate(c, st, m.pred_x_px, m.pred_y_px, max_shift, config)) {
            m.found = true;
            m.c = c;
        } else {
            // The spot moved more than the window follows: look for it in the search disc.
            const detail::Peak pk =
                detail::find_peak(frame, m.pred_x_px, m.pred_y_px, config.search_radius_px, {}, 0);
            if (pk.found) {
                c = measure(frame, pk.x, pk.y, params(i, true));
                const double limit = std::max(config.search_radius_px + 2.0, max_shift);
                if (detail::validate(c, st, m.pred_x_px, m.pred_y_px, limit, config)) {
                    m.found = true;
                    m.from_search = true;
                    m.c = c;
                }
            }
        }
        if (m.found) m.cost = detail::match_cost(m.c, st, m.pred_x_px, m.pred_y_px, config);
    }

    // Orders the found measurements by x for the pair sweeps below. The order
    // of the previous frame is nearly right, so insertion sort is linear.
    void sort_found_by_x(std::size_t n) noexcept {
        order.clear();
        for (std::size_t i = 0; i < n; ++i)
            if (meas[i].found) order.push_back(static_cast<std::uint32_t>(i));
        for (std::size_t a = 1; a < order.size(); ++a) {
            const std::uint32_t v = order[a];
            const double x = meas[v].c.x_px;
            std::size_t b = a;
            while (b > 0 && meas[order[b - 1]].c.x_px > x) {
                order[b] = order[b - 1];
                --b;
            }
            order[b] = v;
        }
    }

    double max_sigma(std::size_t n) const noexcept {
        double m = config.initial_spot_sigma_px;
        for (std::size_t i = 0; i < n; ++i) m = std::max(m, states[i].sigma_px);
        return m;
    }

    // Calls f(a, b, distance^2) for found pairs closer than limit(a, b) <= reach.
    template <typename F>
    void for_close_pairs(double reach, F&& f) noexcept {
        for (std::size_t p = 0; p < order.size(); ++p) {
            const std::size_t a = order[p];
            if (!meas[a].found) continue;
            for (std::size_t q = p + 1; q < order.size(); ++q) {
                const std::size_t b = order[q];
                const double dx = meas[b].c.x_px - meas[a].c.x_px;
                if (dx > reach) break;
                if (!meas[b].found) continue;
                const double dy = meas[b].c.y_px - meas[a].c.y_px;
                if (std::fabs(dy) > reach) continue;
                f(a, b, dx * dx + dy * dy);
                if (!meas[a].found) break;
            }
        }
    }

    // Phase 2: no two ids on one spot.
    void resolve_conflicts(std::size_t n) noexcept {
        sort_found_by_x(n);
        const double reach = detail::same_spot_distance_px(max_sigma(n), max_sigma(n));
        for_close_pairs(reach, [&](std::size_t a, std::size_t b, double d2) {
            const double lim = detail::same_spot_distance_px(sigma_of(a), sigma_of(b));
            if (d2 >= lim * lim) return;
            // Keep the pair in seed order so that the outcome does not depend on x order.
            const std::size_t lo = std::min(a, b), hi = std::max(a, b);
            const detail::ConflictOutcome o =
                detail::resolve_conflict(meas[lo], states[lo], meas[hi], states[hi]);
            if (o.merged) merged[lo] = merged[hi] = 1;
            meas[o.a_keeps ? hi : lo].found = false;
        });
    }

    // Phase 3: lost ids look for an unclaimed spot near where they were.
    template <typename Pixel>
    void reacquire(const ImageView<Pixel>& frame, std::size_t i) noexcept {
        Measurement& m = meas[i];
        const Spot& sp = spots[i];
        const TrackState& st = states[i];
        m.pred_x_px = sp.x_px;
        m.pred_y_px = sp.y_px;
        const double exclusion = detail::merge_distance_px(sigma_of(i), sigma_of(i));
        const detail::Peak pk =
            detail::find_peak(frame, sp.x_px, sp.y_px, config.reacquire_radius_px, claimed, exclusion);
        if (!pk.found) return;
        const CentroidResult c = measure(frame, pk.x, pk.y, params(i, true));
        if (!detail::validate(c, st, sp.x_px, sp.y_px, config.reacquire_radius_px + 2.0, config)) return;
        for (const Point& p : claimed) {
            if (distance(p.x_px - c.x_px, p.y_px - c.y_px) <
                detail::same_spot_distance_px(sigma_of(i), sigma_of(i)))
                return;  // slid onto a spot another id holds
        }
        m.found = true;
        m.from_search = true;
        m.c = c;
        claimed.push_back(Point{c.x_px, c.y_px});
    }

    void flag_shared_light(std::size_t n) noexcept {
        sort_found_by_x(n);
        const double reach = detail::merge_distance_px(max_sigma(n), max_sigma(n));
        for_close_pairs(reach, [&](std::size_t a, std::size_t b, double d2) {
            const double lim = detail::merge_distance_px(sigma_of(a), sigma_of(b));
            if (d2 < lim * lim) merged[a] = merged[b] = 1;
        });
    }

    template <typename Pixel>
    std::span<const Spot> track(const ImageView<Pixel>& frame) noexcept {
        const std::size_t n = spots.size();
        std::fill_n(merged.begin(), n, std::uint8_t{0});
        if (frame.empty()) {
            for (std::size_t i = 0; i < n; ++i) mark_lost(i);
            return spots;
        }
        prefetch_windows(frame, n);
        for (std::size_t i = 0; i < n; ++i) {
            meas[i].found = false;
            meas[i].from_search = false;
            if (states[i].pending || spots[i].state != SpotState::kLost) measure_predicted(frame, i);
        }
        resolve_conflicts(n);
        claimed.clear();
        for (std::size_t i = 0; i < n; ++i)
            if (meas[i].found) claimed.push_back(Point{meas[i].c.x_px, meas[i].c.y_px});
        for (std::size_t i = 0; i < n; ++i) {
            const bool was_lost = !states[i].pending && spots[i].state == SpotState::kLost;
            if (was_lost) reacquire(frame, i);
        }
        flag_shared_light(n);
        for (std::size_t i = 0; i < n; ++i) {
            if (meas[i].found) {
                accept(i, meas[i]);
            } else {
                mark_lost(i);
            }
        }
        ++frame_counter;
        return spots;
    }

    template <typename Pixel>
    std::size_t detect(const ImageView<Pixel>& frame) {
        if (!detector.fits(frame.width(), frame.height()))
            detector.reserve(frame.width(), frame.height(), config.detect_tile_px, 4 * config.max_spots);
        const std::size_t n = detector.detect(frame, config, detections, stats);
        spots.clear();
        states.clear();
        for (std::size_t i = 0; i < n; ++i) {
            const detail::Detection& d = detections[i];
            Spot sp;
            sp.id = static_cast<std::uint16_t>(i);
            sp.state = SpotState::kTracked;
            sp.flags = d.clipped ? spot_flags::kNearEdge : 0;
            sp.x_px = d.x_px;
            sp.y_px = d.y_px;
            sp.intensity = d.intensity;
            sp.background = d.background;
            sp.size_px = d.size_px;
            sp.roundness = d.roundness;
            sp.snr = d.snr;
            sp.frames_seen = 1;
            spots.push_back(sp);
            TrackState st;
            st.pending = false;
            st.found_last = true;
            st.level = d.intensity;
            st.sigma_px = d.sigma_px;
            st.noise_dn = d.noise;
            states.push_back(st);
        }
        return n;
    }
};

Tracker::Tracker(const TrackerConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

void Tracker::reserve(int max_width, int max_height) {
    impl_->detector.reserve(max_width, max_height, impl_->config.detect_tile_px, 4 * impl_->config.max_spots);
}

TrackerError Tracker::set_seeds(std::span<const Seed> seeds, std::size_t* bad_index) {
    Impl& im = *impl_;
    if (seeds.size() > im.config.max_spots) {
        if (bad_index) *bad_index = im.config.max_spots;
        return TrackerError::kTooManySeeds;
    }
    const TrackerError e = detail::check_seed_list(seeds, bad_index);
    if (e != TrackerError::kNone) return e;
    im.spots.clear();
    im.states.clear();
    for (const Seed& s : seeds) {
        Spot sp;
        sp.id = s.id;
        sp.state = SpotState::kLost;
        sp.x_px = s.x_px;
        sp.y_px = s.y_px;
        im.spots.push_back(sp);
        im.states.push_back(TrackState{});
    }
    return TrackerError::kNone;
}

std::size_t Tracker::detect_and_seed(Gray8View frame) { return impl_->detect(frame); }
std::size_t Tracker::detect_and_seed(Gray16View frame) { return impl_->detect(frame); }
std::span<const Spot> Tracker::track(Gray8View frame) { return impl_->track(frame); }
std::span<const Spot> Tracker::track(Gray16View frame) { return impl_->track(frame); }
std::span<const Spot> Tracker::spots() const noexcept { return impl_->spots; }
const TrackerConfig& Tracker::config() const noexcept { return impl_->config; }
const DetectionStats& Tracker::detection_stats() const noexcept { return impl_->stats; }

TrackerError Tracker::check_seeds(std::span<const Seed> seeds, int width, int height,
                                  std::size_t* bad_index) noexcept {
    return emask::tracker::check_seeds(seeds, width, height, bad_index);
}

}  // namespace emask::tracker
