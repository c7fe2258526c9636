// SYNC (COB-ID 0x080, the default of 0x1005).
//
// Without a counter (0x1019 = 0) SYNC has DLC 0. With a counter overflow value
// of 2..240 in 0x1019 it has DLC 1 and carries a counter 1..240 that wraps
// back to 1 after the overflow value.
#pragma once

#include <cstdint>
#include <optional>

#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol::canopen {

inline constexpr std::uint16_t kSyncCobId = 0x080;
inline constexpr std::uint8_t kSyncCounterMin = 1;
inline constexpr std::uint8_t kSyncCounterMax = 240;

struct Sync {
    std::optional<std::uint8_t> counter;  // 1..240 when present

    friend bool operator==(const Sync&, const Sync&) = default;
};

// Errors: kFieldOutOfRange "Sync.counter" (counter not 1..240).
Result<CanFrame> encode_sync(const Sync& sync) noexcept;

// Errors: check_frame() errors; kFieldOutOfRange "Sync.cob_id" (id != 0x080);
//         kWrongLength "Sync.len" (len not 0 or 1);
//         kFieldOutOfRange "Sync.counter" (counter not 1..240).
Result<Sync> decode_sync(const CanFrame& frame) noexcept;

// The counter that follows `counter` for a given 0x1019 overflow value
// (2..240): 1, 2, ..., overflow, 1, ... Precondition: both in range.
constexpr std::uint8_t next_sync_counter(std::uint8_t counter, std::uint8_t overflow) noexcept {
    return counter >= overflow ? kSyncCounterMin : static_cast<std::uint8_t>(counter + 1);
}

}  // namespace emask::protocol::canopen
