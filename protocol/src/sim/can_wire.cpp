#include "emask/protocol/sim/can_wire.hpp"

#include <algorithm>

#include "emask/protocol/bytes.hpp"

namespace emask::protocol::sim {

using canopen::kCanDataOffset;
using canopen::kCanEffFlag;
using canopen::kCanErrFlag;
using canopen::kCanLenOffset;
using canopen::kCanMaxDataLength;
using canopen::kCanRtrFlag;
using canopen::kCanSffMask;

std::array<std::uint8_t, kCanRecordBytes> encode_can_record(const CanRecord& record) noexcept {
    std::array<std::uint8_t, kCanRecordBytes> out{};
    store_le<std::uint32_t>(out.data(), record.frame.can_id);
    out[kCanLenOffset] = record.frame.len;
    // bytes 5..7 (__pad, __res0, len8_dlc) stay 0
    std::copy(record.frame.data.begin(), record.frame.data.end(), out.begin() + kCanDataOffset);
    store_le<std::uint64_t>(out.data() + kCanRecordTimestampOffset, record.timestamp_us);
    store_le<std::uint32_t>(out.data() + kCanRecordFlagsOffset, record.flags);
    store_le<std::uint32_t>(out.data() + kCanRecordDroppedOffset, record.rx_dropped);
    return out;
}

Result<CanRecord> decode_can_record(std::span<const std::uint8_t> bytes) noexcept {
    if (bytes.size() != kCanRecordBytes) return fail(ErrorCode::kWrongLength, "CanRecord", 0);
    CanRecord r;
    r.frame.can_id = load_le<std::uint32_t>(bytes.data());
    if ((r.frame.can_id & kCanErrFlag) != 0)
        return fail(ErrorCode::kFieldOutOfRange, "CanRecord.frame.can_id.err", 0);
    if ((r.frame.can_id & kCanEffFlag) == 0 && (r.frame.can_id & ~(kCanRtrFlag | kCanSffMask)) != 0)
        return fail(ErrorCode::kFieldOutOfRange, "CanRecord.frame.can_id", 0);
    r.frame.len = bytes[kCanLenOffset];
    if (r.frame.len > kCanMaxDataLength)
        return fail(ErrorCode::kFieldOutOfRange, "CanRecord.frame.len", kCanLenOffset);
    std::copy_n(bytes.begin() + kCanDataOffset, kCanMaxDataLength, r.frame.data.begin());
    r.timestamp_us = load_le<std::uint64_t>(bytes.data() + kCanRecordTimestampOffset);
    r.flags = load_le<std::uint32_t>(bytes.data() + kCanRecordFlagsOffset);
    if ((r.flags & ~can_record_flag::kAll) != 0)
        return fail(ErrorCode::kFieldOutOfRange, "CanRecord.flags", kCanRecordFlagsOffset);
    r.rx_dropped = load_le<std::uint32_t>(bytes.data() + kCanRecordDroppedOffset);
    return r;
}

}  // namespace emask::protocol::sim
