#include "emask/protocol/canopen/frame.hpp"

#include <algorithm>

namespace emask::protocol::canopen {

Result<CanFrame> make_frame(std::uint32_t id, ByteSpan payload) noexcept {
    if (id > kCanSffMask) return fail(ErrorCode::kFieldOutOfRange, "CanFrame.can_id", kCanIdOffset);
    if (payload.size() > kCanMaxDataLength)
        return fail(ErrorCode::kWrongLength, "CanFrame.len", kCanLenOffset);
    CanFrame frame;
    frame.can_id = id;
    frame.len = static_cast<std::uint8_t>(payload.size());
    std::copy(payload.begin(), payload.end(), frame.data.begin());
    return frame;
}

Result<std::uint16_t> check_frame(const CanFrame& frame) noexcept {
    if (frame.can_id & kCanErrFlag)
        return fail(ErrorCode::kFieldOutOfRange, "CanFrame.can_id.err", kCanIdOffset);
    if (frame.can_id & kCanEffFlag)
        return fail(ErrorCode::kFieldOutOfRange, "CanFrame.can_id.eff", kCanIdOffset);
    if (frame.can_id & kCanRtrFlag)
        return fail(ErrorCode::kFieldOutOfRange, "CanFrame.can_id.rtr", kCanIdOffset);
    if (frame.can_id & ~kCanSffMask)
        return fail(ErrorCode::kFieldOutOfRange, "CanFrame.can_id", kCanIdOffset);
    if (frame.len > kCanMaxDataLength) return fail(ErrorCode::kWrongLength, "CanFrame.len", kCanLenOffset);
    return static_cast<std::uint16_t>(frame.can_id);
}

Result<std::uint16_t> check_frame(const CanFrame& frame, std::size_t expected_len,
                                  const char* len_field) noexcept {
    auto id = check_frame(frame);
    if (!id) return id;
    if (frame.len != expected_len) return fail(ErrorCode::kWrongLength, len_field, kCanLenOffset);
    return id;
}

}  // namespace emask::protocol::canopen
