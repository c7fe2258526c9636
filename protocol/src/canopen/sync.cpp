#include "emask/protocol/canopen/sync.hpp"

namespace emask::protocol::canopen {
namespace {

constexpr bool counter_ok(std::uint8_t c) noexcept { return c >= kSyncCounterMin && c <= kSyncCounterMax; }

}  // namespace

Result<CanFrame> encode_sync(const Sync& sync) noexcept {
    if (!sync.counter) return make_frame(kSyncCobId, {});
    if (!counter_ok(*sync.counter)) return fail(ErrorCode::kFieldOutOfRange, "Sync.counter", kCanDataOffset);
    const std::uint8_t payload[1] = {*sync.counter};
    return make_frame(kSyncCobId, payload);
}

Result<Sync> decode_sync(const CanFrame& frame) noexcept {
    auto id = check_frame(frame);
    if (!id) return id.error();
    if (*id != kSyncCobId) return fail(ErrorCode::kFieldOutOfRange, "Sync.cob_id", kCanIdOffset);
    if (frame.len == 0) return Sync{};
    if (frame.len != 1) return fail(ErrorCode::kWrongLength, "Sync.len", kCanLenOffset);
    if (!counter_ok(frame.data[0])) return fail(ErrorCode::kFieldOutOfRange, "Sync.counter", kCanDataOffset);
    return Sync{frame.data[0]};
}

}  // namespace emask::protocol::canopen
