// Fuzzes every CANopen decoder with one 16-byte struct can_frame image (short
// inputs are zero-padded). Every accepted frame must re-encode to the same
// id, length and meaningful data bytes, and decode again to the same value.
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/canopen/cia402.hpp"
#include "emask/protocol/canopen/cob_id.hpp"
#include "emask/protocol/canopen/emcy.hpp"
#include "emask/protocol/canopen/frame.hpp"
#include "emask/protocol/canopen/nmt.hpp"
#include "emask/protocol/canopen/pdo.hpp"
#include "emask/protocol/canopen/sdo.hpp"
#include "emask/protocol/canopen/sync.hpp"

namespace {

using namespace emask::protocol;
using namespace emask::protocol::canopen;

void require(bool condition) {
    if (!condition) std::abort();
}

// Same id and length, and the same bytes within the length.
void require_same_frame(const CanFrame& encoded, const CanFrame& original) {
    require(encoded.can_id == original.can_id);
    require(encoded.len == original.len);
    for (std::size_t i = 0; i < original.len && i < kCanMaxDataLength; ++i)
        require(encoded.data[i] == original.data[i]);
    for (std::size_t i = original.len; i < kCanMaxDataLength; ++i) require(encoded.data[i] == 0);
}

// SDO: bytes that carry no data are zeroed by the encoder, all others equal.
void require_same_sdo(const CanFrame& encoded, const CanFrame& original) {
    require(encoded.can_id == original.can_id);
    require(encoded.len == original.len);
    for (std::size_t i = 0; i < kCanMaxDataLength; ++i) {
        require(encoded.data[i] == original.data[i] || encoded.data[i] == 0);
    }
}

template <typename Decode, typename Encode>
void round_trip(const CanFrame& f, Decode decode, Encode encode) {
    auto decoded = decode(f);
    if (!decoded) return;
    auto encoded = encode(*decoded);
    require(encoded.ok());
    require_same_frame(*encoded, f);
    auto again = decode(*encoded);
    require(again.ok() && *again == *decoded);
}

void fuzz_sdo(const CanFrame& f, std::uint8_t node) {
    if (auto req = decode_sdo_request(f, node)) {
        auto encoded = encode_sdo_request(node, *req);
        require(encoded.ok());
        require_same_sdo(*encoded, f);
        auto again = decode_sdo_request(*encoded, node);
        require(again.ok() && *again == *req);
    }
    if (auto rsp = decode_sdo_response(f, node)) {
        auto encoded = encode_sdo_response(node, *rsp);
        require(encoded.ok());
        require_same_sdo(*encoded, f);
        auto again = decode_sdo_response(*encoded, node);
        require(again.ok() && *again == *rsp);
    }
}

void fuzz_words(const CanFrame& f) {
    const std::uint16_t word = load_le<std::uint16_t>(f.data.data());
    const std::uint32_t dword = load_le<std::uint32_t>(f.data.data() + 4);
    if (auto state = cia402::decode_power_state(word)) {
        const auto m = cia402::state_mask(*state);
        require((word & m.mask) == m.value);
        const std::uint16_t next =
            cia402::next_controlword_toward_enabled(*state, load_le<std::uint16_t>(f.data.data() + 2));
        require((next & ~cia402::cw::kStateMachineBits) == 0);
    }
    (void)cia402::decode_homing_status(word);
    (void)cia402::decode_command(word);
    if (auto mode = cia402::decode_operation_mode(static_cast<std::int8_t>(f.data[2]))) {
        require(static_cast<std::int8_t>(*mode) == static_cast<std::int8_t>(f.data[2]));
    }
    if (auto entry = decode_mapping_entry(dword)) require(encode_mapping_entry(*entry) == dword);
    if (auto cob = decode_pdo_cob_id(dword)) {
        auto back = encode_pdo_cob_id(*cob);
        require(back.ok() && *back == dword);
    }
    if (auto hc = decode_heartbeat_consumer(dword)) {
        auto back = encode_heartbeat_consumer(*hc);
        require(back.ok() && *back == dword);
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::array<std::uint8_t, sizeof(CanFrame)> raw{};
    for (std::size_t i = 0; i < size && i < raw.size(); ++i) raw[i] = data[i];
    const auto f = std::bit_cast<CanFrame>(raw);

    if (auto id = check_frame(f)) {
        auto rebuilt = make_frame(*id, f.payload());
        require(rebuilt.ok());
        require_same_frame(*rebuilt, f);
        if (auto cob = decode_cob_id(*id)) {
            auto back = make_cob_id(cob->function, cob->node);
            require(back.ok() && *back == *id);
        }
    }
    round_trip(f, decode_nmt, encode_nmt);
    round_trip(f, decode_heartbeat, encode_heartbeat);
    round_trip(f, decode_sync, encode_sync);
    round_trip(f, decode_emcy, encode_emcy);

    const auto node = static_cast<std::uint8_t>(f.can_id & 0x7F);
    fuzz_sdo(f, node);
    round_trip(
        f, [&](const CanFrame& x) { return decode_tpdo1(x, node); },
        [&](const auto& v) { return encode_tpdo1(node, v); });
    round_trip(
        f, [&](const CanFrame& x) { return decode_tpdo2(x, node); },
        [&](const auto& v) { return encode_tpdo2(node, v); });
    round_trip(
        f, [&](const CanFrame& x) { return decode_rpdo1(x, node); },
        [&](const auto& v) { return encode_rpdo1(node, v); });
    round_trip(
        f, [&](const CanFrame& x) { return decode_rpdo2(x, node); },
        [&](const auto& v) { return encode_rpdo2(node, v); });
    fuzz_words(f);
    return 0;
}
