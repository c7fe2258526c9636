#include "association.hpp"

#include <algorithm>
#include <cmath>

namespace emask::tracker::detail {

namespace {
double distance(double dx, double dy) noexcept { return std::sqrt(dx * dx + dy * dy); }
constexpr double kMergedLevelFraction = 0.7;  // of the sum of both levels
}  // namespace

bool validate(const CentroidResult& c, const TrackState& st, double px, double py, double max_shift_px,
              const TrackerConfig& config) noexcept {
    if (!c.ok || !c.converged || !(c.snr >= config.min_snr) || !(c.intensity > 0)) return false;
    if (distance(c.x_px - px, c.y_px - py) > max_shift_px) return false;
    if (st.level > 0) {
        const double ratio = c.intensity / st.level;
        if (ratio < config.min_intensity_ratio || ratio > config.max_intensity_ratio) return false;
    }
    if (st.sigma_px > 0 && c.sigma_px > 0 && config.max_size_ratio > 1.0) {
        const double ratio = c.sigma_px / st.sigma_px;
        if (ratio > config.max_size_ratio || ratio < 1.0 / config.max_size_ratio) return false;
    }
    return true;
}

double match_cost(const CentroidResult& c, const TrackState& st, double px, double py,
                  const TrackerConfig& config) noexcept {
    const double shift = distance(c.x_px - px, c.y_px - py) / std::max(config.search_radius_px, 1.0);
    const double level = st.level > 0 && c.intensity > 0 ? std::fabs(std::log(c.intensity / st.level)) : 0.0;
    return shift + level;
}

double same_spot_distance_px(double sigma_a_px, double sigma_b_px) noexcept {
    return std::max(1.0, 0.5 * (sigma_a_px + sigma_b_px));
}

double merge_distance_px(double sigma_a_px, double sigma_b_px) noexcept {
    return 2.0 * (sigma_a_px + sigma_b_px);
}

ConflictOutcome resolve_conflict(const Measurement& a, const TrackState& sa, const Measurement& b,
                                 const TrackState& sb) noexcept {
    ConflictOutcome out;
    // An id that was tracked keeps priority over one coming back from lost.
    if (sa.found_last != sb.found_last) {
        out.a_keeps = sa.found_last;
    } else {
        out.a_keeps = a.cost <= b.cost;
    }
    const Measurement& keep = out.a_keeps ? a : b;
    if (sa.level > 0 && sb.level > 0 && sa.found_last && sb.found_last)
        out.merged = keep.c.intensity >= kMergedLevelFraction * (sa.level + sb.level);
    return out;
}

}  // namespace emask::tracker::detail
