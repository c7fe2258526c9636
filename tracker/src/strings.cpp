#include "emask/tracker/tracker.hpp"

namespace emask::tracker {

const char* to_string(SpotState state) noexcept {
    switch (state) {
        case SpotState::kTracked: return "tracked";
        case SpotState::kLost: return "lost";
        case SpotState::kReacquired: return "reacquired";
    }
    return "unknown";
}

const char* to_string(TrackerError error) noexcept {
    switch (error) {
        case TrackerError::kNone: return "none";
        case TrackerError::kTooManySeeds: return "too many seeds";
        case TrackerError::kDuplicateId: return "duplicate seed id";
        case TrackerError::kBadCoordinate: return "bad seed coordinate";
        case TrackerError::kFrameTooLarge: return "frame larger than reserved";
    }
    return "unknown";
}

}  // namespace emask::tracker
