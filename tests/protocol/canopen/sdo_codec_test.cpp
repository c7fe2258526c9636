// SDO frame codecs: one hand-written golden frame per command specifier (and
// per n / e / s combination) in both directions, aborts, bounds, round trips.
// Node 5 throughout: requests on 0x605, responses on 0x585.
#include <gtest/gtest.h>

#include <random>

#include "emask/protocol/canopen/sdo.hpp"
#include "test_util.hpp"

namespace emask::protocol::canopen {
namespace {

using test::fails_with;
using test::frame;

constexpr std::uint8_t kNode = 5;

SdoInitiate expedited(std::uint16_t index, std::uint8_t sub, std::initializer_list<std::uint8_t> data) {
    SdoInitiate m;
    m.index = index;
    m.sub = sub;
    m.expedited = true;
    m.size_indicated = true;
    m.size = static_cast<std::uint32_t>(data.size());
    std::copy(data.begin(), data.end(), m.data.begin());
    return m;
}

SdoInitiate segmented(std::uint16_t index, std::uint8_t sub, std::optional<std::uint32_t> size) {
    SdoInitiate m;
    m.index = index;
    m.sub = sub;
    m.size_indicated = size.has_value();
    m.size = size.value_or(0);
    return m;
}

SdoSegment segment(bool toggle, bool last, std::initializer_list<std::uint8_t> data) {
    SdoSegment m;
    m.toggle = toggle;
    m.last = last;
    m.length = static_cast<std::uint8_t>(data.size());
    std::copy(data.begin(), data.end(), m.data.begin());
    return m;
}

void expect_request_golden(const SdoRequest& message, const CanFrame& wire) {
    auto encoded = encode_sdo_request(kNode, message);
    ASSERT_TRUE(encoded.ok()) << encoded.error().message();
    EXPECT_EQ(*encoded, wire);
    auto decoded = decode_sdo_request(wire, kNode);
    ASSERT_TRUE(decoded.ok()) << decoded.error().message();
    EXPECT_EQ(*decoded, message);
}

void expect_response_golden(const SdoResponse& message, const CanFrame& wire) {
    auto encoded = encode_sdo_response(kNode, message);
    ASSERT_TRUE(encoded.ok()) << encoded.error().message();
    EXPECT_EQ(*encoded, wire);
    auto decoded = decode_sdo_response(wire, kNode);
    ASSERT_TRUE(decoded.ok()) << decoded.error().message();
    EXPECT_EQ(*decoded, message);
}

// --------------------------------------------------------------- requests ---

TEST(canopen_SdoCodec, InitiateDownloadExpeditedGoldens) {
    // 0x6060:00 = 3 (profile velocity), 1 byte: n = 3, e = s = 1
    expect_request_golden(expedited(0x6060, 0, {0x03}),
                          frame(0x605, {0x2F, 0x60, 0x60, 0x00, 0x03, 0, 0, 0}));
    // 0x6040:00 = 0x000F, 2 bytes
    expect_request_golden(expedited(0x6040, 0, {0x0F, 0x00}),
                          frame(0x605, {0x2B, 0x40, 0x60, 0x00, 0x0F, 0x00, 0, 0}));
    // 0x2000:01 = AA BB CC, 3 bytes
    expect_request_golden(expedited(0x2000, 1, {0xAA, 0xBB, 0xCC}),
                          frame(0x605, {0x27, 0x00, 0x20, 0x01, 0xAA, 0xBB, 0xCC, 0x00}));
    // 0x1800:01 = 0xC0000185 (TPDO1 invalid, no RTR), 4 bytes
    expect_request_golden(expedited(0x1800, 1, {0x85, 0x01, 0x00, 0xC0}),
                          frame(0x605, {0x23, 0x00, 0x18, 0x01, 0x85, 0x01, 0x00, 0xC0}));
    // size not indicated: 0x22, all four bytes carried
    SdoInitiate unsized = expedited(0x1017, 0, {0x64, 0x00, 0x00, 0x00});
    unsized.size_indicated = false;
    expect_request_golden(unsized, frame(0x605, {0x22, 0x17, 0x10, 0x00, 0x64, 0x00, 0x00, 0x00}));
}

TEST(canopen_SdoCodec, InitiateDownloadSegmentedGoldens) {
    expect_request_golden(segmented(0x1008, 0, 10u),
                          frame(0x605, {0x21, 0x08, 0x10, 0x00, 0x0A, 0x00, 0x00, 0x00}));
    expect_request_golden(segmented(0x1008, 0, 0x01020304u),
                          frame(0x605, {0x21, 0x08, 0x10, 0x00, 0x04, 0x03, 0x02, 0x01}));
    expect_request_golden(segmented(0x1008, 0, std::nullopt),
                          frame(0x605, {0x20, 0x08, 0x10, 0x00, 0, 0, 0, 0}));
}

TEST(canopen_SdoCodec, DownloadSegmentGoldens) {
    expect_request_golden(segment(false, false, {1, 2, 3, 4, 5, 6, 7}),
                          frame(0x605, {0x00, 1, 2, 3, 4, 5, 6, 7}));
    expect_request_golden(segment(true, false, {1, 2, 3, 4, 5, 6, 7}),
                          frame(0x605, {0x10, 1, 2, 3, 4, 5, 6, 7}));
    // toggle 1, 3 bytes, last: 0001 1001 (n = 4)
    expect_request_golden(segment(true, true, {8, 9, 10}), frame(0x605, {0x19, 8, 9, 10, 0, 0, 0, 0}));
    // toggle 0, 7 bytes, last: n = 0
    expect_request_golden(segment(false, true, {1, 2, 3, 4, 5, 6, 7}),
                          frame(0x605, {0x01, 1, 2, 3, 4, 5, 6, 7}));
    // toggle 0, 1 byte, last: n = 6
    expect_request_golden(segment(false, true, {0x42}), frame(0x605, {0x0D, 0x42, 0, 0, 0, 0, 0, 0}));
    // empty last segment: n = 7
    expect_request_golden(segment(false, true, {}), frame(0x605, {0x0F, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(canopen_SdoCodec, UploadRequestGoldens) {
    expect_request_golden(SdoInitiateUploadRequest{0x6041, 0},
                          frame(0x605, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}));
    expect_request_golden(SdoInitiateUploadRequest{0x1018, 4},
                          frame(0x605, {0x40, 0x18, 0x10, 0x04, 0, 0, 0, 0}));
    expect_request_golden(SdoUploadSegmentRequest{false}, frame(0x605, {0x60, 0, 0, 0, 0, 0, 0, 0}));
    expect_request_golden(SdoUploadSegmentRequest{true}, frame(0x605, {0x70, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(canopen_SdoCodec, ClientAbortGolden) {
    expect_request_golden(SdoAbort{0x6041, 0, SdoAbortCode::kTimeout},
                          frame(0x605, {0x80, 0x41, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05}));
    expect_request_golden(SdoAbort{0x1008, 0, SdoAbortCode::kToggleBit},
                          frame(0x605, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05}));
    expect_request_golden(SdoAbort{0x6064, 0, SdoAbortCode::kParameterIncompatible},
                          frame(0x605, {0x80, 0x64, 0x60, 0x00, 0x43, 0x00, 0x04, 0x06}));
}

// -------------------------------------------------------------- responses ---

TEST(canopen_SdoCodec, DownloadResponseGoldens) {
    expect_response_golden(SdoInitiateDownloadResponse{0x6040, 0},
                           frame(0x585, {0x60, 0x40, 0x60, 0x00, 0, 0, 0, 0}));
    expect_response_golden(SdoDownloadSegmentResponse{false}, frame(0x585, {0x20, 0, 0, 0, 0, 0, 0, 0}));
    expect_response_golden(SdoDownloadSegmentResponse{true}, frame(0x585, {0x30, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(canopen_SdoCodec, UploadResponseExpeditedGoldens) {
    // 0x6061 = 3: 1 byte
    expect_response_golden(expedited(0x6061, 0, {0x03}),
                           frame(0x585, {0x4F, 0x61, 0x60, 0x00, 0x03, 0, 0, 0}));
    // statusword 0x0637: 2 bytes
    expect_response_golden(expedited(0x6041, 0, {0x37, 0x06}),
                           frame(0x585, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0, 0}));
    expect_response_golden(expedited(0x2001, 2, {1, 2, 3}),
                           frame(0x585, {0x47, 0x01, 0x20, 0x02, 1, 2, 3, 0}));
    // device type 0x00020192: 4 bytes
    expect_response_golden(expedited(0x1000, 0, {0x92, 0x01, 0x02, 0x00}),
                           frame(0x585, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
    SdoInitiate unsized = expedited(0x1000, 0, {0x92, 0x01, 0x02, 0x00});
    unsized.size_indicated = false;
    expect_response_golden(unsized, frame(0x585, {0x42, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
}

TEST(canopen_SdoCodec, UploadResponseSegmentedGoldens) {
    expect_response_golden(segmented(0x1008, 0, 100u),
                           frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x64, 0x00, 0x00, 0x00}));
    expect_response_golden(segmented(0x1008, 0, std::nullopt),
                           frame(0x585, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}));
    expect_response_golden(segment(false, false, {'e', 'm', 'a', 's', 'k', '-', 'd'}),
                           frame(0x585, {0x00, 'e', 'm', 'a', 's', 'k', '-', 'd'}));
    // toggle 1, 2 bytes, last: 0001 1011 (n = 5)
    expect_response_golden(segment(true, true, {'r', 'v'}), frame(0x585, {0x1B, 'r', 'v', 0, 0, 0, 0, 0}));
}

TEST(canopen_SdoCodec, ServerAbortGoldens) {
    expect_response_golden(SdoAbort{0x6060, 0, SdoAbortCode::kValueInvalid},
                           frame(0x585, {0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06}));
    expect_response_golden(SdoAbort{0x1234, 5, SdoAbortCode::kObjectDoesNotExist},
                           frame(0x585, {0x80, 0x34, 0x12, 0x05, 0x00, 0x00, 0x02, 0x06}));
    expect_response_golden(SdoAbort{0x1A00, 1, SdoAbortCode::kMappingTooLong},
                           frame(0x585, {0x80, 0x00, 0x1A, 0x01, 0x42, 0x00, 0x04, 0x06}));
    expect_response_golden(SdoAbort{0x1008, 0, SdoAbortCode::kLengthMismatch},
                           frame(0x585, {0x80, 0x08, 0x10, 0x00, 0x10, 0x00, 0x07, 0x06}));
    // A code this library does not name still round-trips.
    expect_response_golden(SdoAbort{0x2000, 0, static_cast<SdoAbortCode>(0x0800FFFF)},
                           frame(0x585, {0x80, 0x00, 0x20, 0x00, 0xFF, 0xFF, 0x00, 0x08}));
}

TEST(canopen_SdoCodec, AbortCodeValuesAndNames) {
    EXPECT_EQ(to_u32(SdoAbortCode::kToggleBit), 0x05030000U);
    EXPECT_EQ(to_u32(SdoAbortCode::kTimeout), 0x05040000U);
    EXPECT_EQ(to_u32(SdoAbortCode::kInvalidCommand), 0x05040001U);
    EXPECT_EQ(to_u32(SdoAbortCode::kUnsupportedAccess), 0x06010000U);
    EXPECT_EQ(to_u32(SdoAbortCode::kWriteOnly), 0x06010001U);
    EXPECT_EQ(to_u32(SdoAbortCode::kReadOnly), 0x06010002U);
    EXPECT_EQ(to_u32(SdoAbortCode::kObjectDoesNotExist), 0x06020000U);
    EXPECT_EQ(to_u32(SdoAbortCode::kNotMappable), 0x06040041U);
    EXPECT_EQ(to_u32(SdoAbortCode::kMappingTooLong), 0x06040042U);
    EXPECT_EQ(to_u32(SdoAbortCode::kLengthMismatch), 0x06070010U);
    EXPECT_EQ(to_u32(SdoAbortCode::kNoSubIndex), 0x06090011U);
    EXPECT_EQ(to_u32(SdoAbortCode::kValueInvalid), 0x06090030U);
    EXPECT_EQ(to_u32(SdoAbortCode::kValueTooHigh), 0x06090031U);
    EXPECT_EQ(to_u32(SdoAbortCode::kValueTooLow), 0x06090032U);
    EXPECT_EQ(to_u32(SdoAbortCode::kGeneral), 0x08000000U);
    EXPECT_EQ(to_u32(SdoAbortCode::kCannotStore), 0x08000020U);
    EXPECT_EQ(to_u32(SdoAbortCode::kLocalControl), 0x08000021U);
    EXPECT_EQ(to_u32(SdoAbortCode::kDeviceState), 0x08000022U);
    EXPECT_STREQ(to_string(SdoAbortCode::kToggleBit), "toggle bit not alternated");
    EXPECT_STREQ(to_string(static_cast<SdoAbortCode>(0x12345678)), "unknown abort code");
}

// ------------------------------------------------------------------ bounds ---

TEST(canopen_SdoCodec, DecodeRejectsWrongFramesAndCommands) {
    // DLC 7 and 9
    EXPECT_TRUE(fails_with(decode_sdo_request(frame(0x605, {0x40, 0x41, 0x60, 0x00, 0, 0, 0}), kNode),
                           ErrorCode::kWrongLength, "Sdo.len"));
    CanFrame nine = frame(0x605, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0});
    nine.len = 9;
    EXPECT_TRUE(fails_with(decode_sdo_request(nine, kNode), ErrorCode::kWrongLength, "CanFrame.len"));
    // wrong id / direction / node
    EXPECT_TRUE(fails_with(decode_sdo_request(frame(0x606, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0}), kNode),
                           ErrorCode::kFieldOutOfRange, "Sdo.cob_id"));
    EXPECT_TRUE(fails_with(decode_sdo_response(frame(0x605, {0x60, 0x41, 0x60, 0, 0, 0, 0, 0}), kNode),
                           ErrorCode::kFieldOutOfRange, "Sdo.cob_id"));
    EXPECT_TRUE(fails_with(decode_sdo_request(frame(0x600, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0}), 0),
                           ErrorCode::kFieldOutOfRange, "Sdo.node"));
    EXPECT_TRUE(fails_with(decode_sdo_request(frame(0x605 | kCanRtrFlag, {}), kNode),
                           ErrorCode::kFieldOutOfRange, "CanFrame.can_id.rtr"));
    // block transfer and undefined specifiers
    for (std::uint8_t cmd : {0xA0, 0xA4, 0xC0, 0xC6, 0xE0, 0xFF}) {
        EXPECT_TRUE(fails_with(decode_sdo_request(frame(0x605, {cmd, 0, 0, 0, 0, 0, 0, 0}), kNode),
                               ErrorCode::kUnknownOpcode, "Sdo.command"))
            << int{cmd};
        EXPECT_TRUE(fails_with(decode_sdo_response(frame(0x585, {cmd, 0, 0, 0, 0, 0, 0, 0}), kNode),
                               ErrorCode::kUnknownOpcode, "Sdo.command"))
            << int{cmd};
    }
}

TEST(canopen_SdoCodec, DecodeRejectsReservedBitsAndBadN) {
    auto req = [](std::uint8_t cmd) {
        return decode_sdo_request(frame(0x605, {cmd, 0x41, 0x60, 0, 1, 0, 0, 0}), kNode);
    };
    auto rsp = [](std::uint8_t cmd) {
        return decode_sdo_response(frame(0x585, {cmd, 0x41, 0x60, 0, 1, 0, 0, 0}), kNode);
    };
    EXPECT_TRUE(fails_with(req(0x41), ErrorCode::kBadMagic, "Sdo.command.reserved"));  // initiate upload
    EXPECT_TRUE(fails_with(req(0x50), ErrorCode::kBadMagic, "Sdo.command.reserved"));
    EXPECT_TRUE(fails_with(req(0x61), ErrorCode::kBadMagic, "Sdo.command.reserved"));  // upload segment
    EXPECT_TRUE(
        fails_with(req(0x3F), ErrorCode::kBadMagic, "Sdo.command.reserved"));  // initiate download, bit 4
    EXPECT_TRUE(fails_with(req(0x81), ErrorCode::kBadMagic, "Sdo.command.reserved"));  // abort
    EXPECT_TRUE(
        fails_with(rsp(0x61), ErrorCode::kBadMagic, "Sdo.command.reserved"));  // download initiate ack
    EXPECT_TRUE(fails_with(rsp(0x70), ErrorCode::kBadMagic, "Sdo.command.reserved"));
    EXPECT_TRUE(fails_with(rsp(0x21), ErrorCode::kBadMagic, "Sdo.command.reserved"));  // download segment ack
    EXPECT_TRUE(
        fails_with(rsp(0x5B), ErrorCode::kBadMagic, "Sdo.command.reserved"));  // upload initiate, bit 4
    EXPECT_TRUE(fails_with(rsp(0x88), ErrorCode::kBadMagic, "Sdo.command.reserved"));
    // n is only meaningful with e = s = 1
    EXPECT_TRUE(fails_with(req(0x26), ErrorCode::kInconsistent, "SdoInitiate.n"));  // e, no s
    EXPECT_TRUE(fails_with(req(0x25), ErrorCode::kInconsistent, "SdoInitiate.n"));  // s, no e
    EXPECT_TRUE(fails_with(req(0x2C), ErrorCode::kInconsistent, "SdoInitiate.n"));
    EXPECT_TRUE(fails_with(rsp(0x45), ErrorCode::kInconsistent, "SdoInitiate.n"));
    // abort code 0 is not an abort
    EXPECT_TRUE(fails_with(decode_sdo_response(frame(0x585, {0x80, 0x41, 0x60, 0, 0, 0, 0, 0}), kNode),
                           ErrorCode::kFieldOutOfRange, "SdoAbort.code"));
}

TEST(canopen_SdoCodec, DecodeIgnoresBytesThatCarryNoData) {
    auto clean = decode_sdo_response(frame(0x585, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0x00, 0x00}), kNode);
    auto junk = decode_sdo_response(frame(0x585, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0xFF, 0xEE}), kNode);
    ASSERT_TRUE(clean.ok());
    ASSERT_TRUE(junk.ok());
    EXPECT_EQ(*clean, *junk);
    auto ack = decode_sdo_response(frame(0x585, {0x60, 0x40, 0x60, 0x00, 0xDE, 0xAD, 0xBE, 0xEF}), kNode);
    ASSERT_TRUE(ack.ok());
    EXPECT_EQ(*ack, (SdoResponse{SdoInitiateDownloadResponse{0x6040, 0}}));
    auto seg = decode_sdo_response(frame(0x585, {0x1B, 'r', 'v', 9, 9, 9, 9, 9}), kNode);
    ASSERT_TRUE(seg.ok());
    EXPECT_EQ(*seg, SdoResponse{segment(true, true, {'r', 'v'})});
}

TEST(canopen_SdoCodec, EncodeBounds) {
    EXPECT_TRUE(fails_with(encode_sdo_request(0, SdoUploadSegmentRequest{}), ErrorCode::kFieldOutOfRange,
                           "Sdo.node"));
    EXPECT_TRUE(fails_with(encode_sdo_request(128, SdoUploadSegmentRequest{}), ErrorCode::kFieldOutOfRange,
                           "Sdo.node"));
    EXPECT_TRUE(encode_sdo_request(1, SdoUploadSegmentRequest{}).ok());
    EXPECT_TRUE(encode_sdo_response(127, SdoInitiateDownloadResponse{}).ok());
    EXPECT_TRUE(fails_with(encode_sdo_response(0, SdoInitiateDownloadResponse{}), ErrorCode::kFieldOutOfRange,
                           "Sdo.node"));
    SdoInitiate m = expedited(0x6040, 0, {1});
    m.size = 0;
    EXPECT_TRUE(fails_with(encode_sdo_request(kNode, m), ErrorCode::kFieldOutOfRange, "SdoInitiate.size"));
    m.size = 5;
    EXPECT_TRUE(fails_with(encode_sdo_request(kNode, m), ErrorCode::kFieldOutOfRange, "SdoInitiate.size"));
    m.size = 4;
    EXPECT_TRUE(encode_sdo_request(kNode, m).ok());
    m.size_indicated = false;
    m.size = 3;
    EXPECT_TRUE(fails_with(encode_sdo_response(kNode, m), ErrorCode::kFieldOutOfRange, "SdoInitiate.size"));
    SdoInitiate s = segmented(0x1008, 0, std::nullopt);
    s.size = 7;
    EXPECT_TRUE(fails_with(encode_sdo_request(kNode, s), ErrorCode::kInconsistent, "SdoInitiate.size"));
    SdoSegment seg = segment(false, true, {1, 2, 3, 4, 5, 6, 7});
    EXPECT_TRUE(encode_sdo_request(kNode, seg).ok());
    seg.length = 8;
    EXPECT_TRUE(fails_with(encode_sdo_request(kNode, seg), ErrorCode::kFieldOutOfRange, "SdoSegment.length"));
    EXPECT_TRUE(fails_with(encode_sdo_response(kNode, SdoAbort{0x1000, 0, SdoAbortCode::kNone}),
                           ErrorCode::kFieldOutOfRange, "SdoAbort.code"));
}

// ------------------------------------------------------------- round trip ---

SdoInitiate random_initiate(std::mt19937& rng) {
    SdoInitiate m;
    m.index = static_cast<std::uint16_t>(rng());
    m.sub = static_cast<std::uint8_t>(rng());
    m.expedited = rng() % 2;
    m.size_indicated = rng() % 2;
    if (m.expedited) {
        m.size = m.size_indicated ? 1 + rng() % 4 : 4;
        for (std::uint32_t i = 0; i < m.size; ++i) m.data[i] = static_cast<std::uint8_t>(rng());
    } else {
        m.size = m.size_indicated ? static_cast<std::uint32_t>(rng()) : 0;
    }
    return m;
}

SdoSegment random_segment(std::mt19937& rng) {
    SdoSegment m;
    m.toggle = rng() % 2;
    m.last = rng() % 2;
    m.length = static_cast<std::uint8_t>(rng() % 8);
    for (std::uint8_t i = 0; i < m.length; ++i) m.data[i] = static_cast<std::uint8_t>(rng());
    return m;
}

SdoAbort random_abort(std::mt19937& rng) {
    return SdoAbort{static_cast<std::uint16_t>(rng()), static_cast<std::uint8_t>(rng()),
                    static_cast<SdoAbortCode>(1 + rng() % 0xFFFFFFFEU)};
}

TEST(canopen_SdoCodec, RandomRoundTrips) {
    std::mt19937 rng(20240501);
    for (int i = 0; i < 5000; ++i) {
        const auto node = static_cast<std::uint8_t>(1 + rng() % 127);
        SdoRequest request;
        SdoResponse response;
        switch (rng() % 5) {
            case 0:
                request = random_initiate(rng);
                response = random_initiate(rng);
                break;
            case 1:
                request = random_segment(rng);
                response = random_segment(rng);
                break;
            case 2:
                request = SdoInitiateUploadRequest{static_cast<std::uint16_t>(rng()),
                                                   static_cast<std::uint8_t>(rng())};
                response = SdoInitiateDownloadResponse{static_cast<std::uint16_t>(rng()),
                                                       static_cast<std::uint8_t>(rng())};
                break;
            case 3:
                request = SdoUploadSegmentRequest{rng() % 2 == 0};
                response = SdoDownloadSegmentResponse{rng() % 2 == 0};
                break;
            default:
                request = random_abort(rng);
                response = random_abort(rng);
                break;
        }
        auto req_frame = encode_sdo_request(node, request);
        ASSERT_TRUE(req_frame.ok());
        EXPECT_EQ(req_frame->can_id, 0x600U + node);
        EXPECT_EQ(req_frame->len, 8);
        auto req_back = decode_sdo_request(*req_frame, node);
        ASSERT_TRUE(req_back.ok()) << req_back.error().message();
        EXPECT_EQ(*req_back, request);
        auto rsp_frame = encode_sdo_response(node, response);
        ASSERT_TRUE(rsp_frame.ok());
        EXPECT_EQ(rsp_frame->can_id, 0x580U + node);
        auto rsp_back = decode_sdo_response(*rsp_frame, node);
        ASSERT_TRUE(rsp_back.ok()) << rsp_back.error().message();
        EXPECT_EQ(*rsp_back, response);
    }
}

}  // namespace
}  // namespace emask::protocol::canopen
