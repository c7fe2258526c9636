#include "emask/protocol/canopen/emcy.hpp"

#include <algorithm>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/canopen/cob_id.hpp"

namespace emask::protocol::canopen {

Result<CanFrame> encode_emcy(const Emcy& emcy) noexcept {
    if (!is_valid_node_id(emcy.node)) return fail(ErrorCode::kFieldOutOfRange, "Emcy.node", kCanIdOffset);
    std::uint8_t payload[8] = {};
    ByteWriter w(payload);
    w.write(emcy.code);
    w.write(emcy.error_register);
    w.write_bytes(emcy.manufacturer);
    return make_frame(base_id(CobFunction::kEmcy) + emcy.node, payload);
}

Result<Emcy> decode_emcy(const CanFrame& frame) noexcept {
    auto id = check_frame(frame);
    if (!id) return id.error();
    auto cob = decode_cob_id(*id);
    if (!cob || cob->function != CobFunction::kEmcy) {
        return fail(ErrorCode::kFieldOutOfRange, "Emcy.cob_id", kCanIdOffset);
    }
    if (frame.len != 8) return fail(ErrorCode::kWrongLength, "Emcy.len", kCanLenOffset);
    Emcy emcy;
    emcy.node = cob->node;
    ByteReader r(frame.payload());
    r.read(emcy.code);
    r.read(emcy.error_register);
    ByteSpan vendor;
    r.read_span(emcy.manufacturer.size(), vendor);
    std::copy(vendor.begin(), vendor.end(), emcy.manufacturer.begin());
    return emcy;
}

}  // namespace emask::protocol::canopen
