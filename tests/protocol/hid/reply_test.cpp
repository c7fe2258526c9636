// Reply (docs/protocol.md §1.6) and its typed payloads (§1.7).
#include <gtest/gtest.h>

#include <string>

#include "emask/protocol/crc32.hpp"
#include "emask/protocol/hid/reply.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"
#include "test_util.hpp"

namespace emask::protocol::hid {
namespace {

using test::Bytes;
using test::encoded;
using test::expect_error;
using test::report;

// --- payloads ---------------------------------------------------------------

const Bytes kInfoPayload = {
    0x01, 0x00,              // protocol version 1
    0x40, 0x00,              // report size 64
    0x27, 0x00, 0x00, 0x00,  // scan | track | coax | storage
    0x80, 0x00,              // max spots 128
    '0',  '.',  '1',  '.',  '0', 0,   0,   0,   0,   0,   0,   0,   0, 0, 0, 0,  // firmware "0.1.0"
    'r',  'o',  'c',  'k',  '-', '4', 'c', '-', 'p', 'l', 'u', 's', 0, 0, 0, 0,  // board "rock-4c-plus"
};

InfoReply golden_info() {
    InfoReply i;
    i.protocol_version = 1;
    i.report_size = ReportSize::kFullSpeed;
    i.capabilities = capability::kScan | capability::kTrack | capability::kLightCoax | capability::kStorage;
    i.max_spots = 128;
    i.firmware_version = *InfoText::from("0.1.0");
    i.board_name = *InfoText::from("rock-4c-plus");
    return i;
}

const Bytes kSessionPayload = {
    0x00,
    0x00,  // start index 0
    0x03,
    0x00,  // 3 sessions on the device
    0x02,  // 2 entries here
    // session 7: scan, complete, created 0x00061E2A3B4C5D6E us, 1000000 bytes, 3 files
    0x07,
    0x00,
    0x00,
    0x00,
    0x00,
    0x01,
    0x6E,
    0x5D,
    0x4C,
    0x3B,
    0x2A,
    0x1E,
    0x06,
    0x00,
    0x40,
    0x42,
    0x0F,
    0x00,
    0x03,
    0x00,
    // session 8: track, incomplete, all zero
    0x08,
    0x00,
    0x00,
    0x00,
    0x01,
    0x00,
    0,
    0,
    0,
    0,
    0,
    0,
    0,
    0,
    0,
    0,
    0,
    0,
    0,
    0,
};

SessionList golden_sessions() {
    SessionList l;
    l.start_index = 0;
    l.total_sessions = 3;
    l.count = 2;
    l.entries[0] = SessionEntry{7, SessionKind::kScan, true, 0x00061E2A3B4C5D6EULL, 1000000, 3};
    l.entries[1] = SessionEntry{8, SessionKind::kTrack, false, 0, 0, 0};
    return l;
}

const Bytes kFetchPayload = {0x33, 0x00, 0x40, 0xE2, 0x01, 0x00, 0x26, 0x39, 0xF4, 0xCB};

FetchBlobReply golden_fetch() { return FetchBlobReply{0x0033, 123456, 0xCBF43926}; }

template <typename T>
Bytes encoded_payload(const T& value) {
    Bytes out(kMaxReplyPayloadBytes, 0xA5);
    auto n = encode(value, MutableByteSpan(out));
    EXPECT_TRUE(n.ok()) << (n.ok() ? "" : n.error().message());
    out.resize(n.ok() ? *n : 0);
    return out;
}

TEST(HidReplyPayload, InfoGoldenBothWays) {
    EXPECT_EQ(kInfoPayload.size(), kInfoReplyBytes);
    EXPECT_EQ(encoded_payload(golden_info()), kInfoPayload);
    auto d = decode_info_reply(kInfoPayload);
    ASSERT_TRUE(d.ok()) << d.error().message();
    EXPECT_EQ(*d, golden_info());
}

TEST(HidReplyPayload, InfoBounds) {
    for (std::size_t n : {0, 41, 43, 55}) {
        Bytes b = kInfoPayload;
        b.resize(n, 0);
        expect_error(decode_info_reply(b), ErrorCode::kWrongLength, "InfoReply", n);
    }
    Bytes b = kInfoPayload;
    b[2] = 0x00, b[3] = 0x04;  // 1024
    EXPECT_EQ(decode_info_reply(b)->report_size, ReportSize::kHighSpeed);
    b[2] = 0x41, b[3] = 0x00;  // 65
    expect_error(decode_info_reply(b), ErrorCode::kFieldOutOfRange, "InfoReply.report_size", 2);
    b = kInfoPayload;
    b[4] = 0x7F;  // every defined capability
    EXPECT_EQ(decode_info_reply(b)->capabilities, capability::kAll);
    b[4] = 0x80;  // bit 7 reserved
    expect_error(decode_info_reply(b), ErrorCode::kBadMagic, "InfoReply.capabilities", 4);
    b = kInfoPayload;
    b[7] = 0x80;  // bit 31 reserved
    expect_error(decode_info_reply(b), ErrorCode::kBadMagic, "InfoReply.capabilities", 4);
    // A byte after the NUL terminator is not padding.
    b = kInfoPayload;
    b[10 + 6] = 'x';
    expect_error(decode_info_reply(b), ErrorCode::kBadMagic, "InfoReply.firmware_version", 16);
    // Non-printable characters.
    b = kInfoPayload;
    b[26] = 0x7F;
    expect_error(decode_info_reply(b), ErrorCode::kFieldOutOfRange, "InfoReply.board_name", 26);
    b[26] = 0x1F;
    expect_error(decode_info_reply(b), ErrorCode::kFieldOutOfRange, "InfoReply.board_name", 26);
    // Full 16-char texts (no NUL at all) and empty ones are fine.
    b = kInfoPayload;
    for (std::size_t i = 10; i < 26; ++i) b[i] = '~';
    for (std::size_t i = 26; i < 42; ++i) b[i] = 0;
    auto d = decode_info_reply(b);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->firmware_version.view(), std::string(16, '~'));
    EXPECT_TRUE(d->board_name.empty());
    EXPECT_EQ(encoded_payload(*d), b);
    // Encoder refusals.
    InfoReply i = golden_info();
    i.report_size = static_cast<ReportSize>(128);
    Bytes out(64);
    expect_error(encode(i, out), ErrorCode::kFieldOutOfRange, "InfoReply.report_size", 2);
    i = golden_info();
    i.board_name = *InfoText::from("tab\there");
    expect_error(encode(i, out), ErrorCode::kFieldOutOfRange, "InfoReply.board_name", 26);
    i = golden_info();
    i.firmware_version = *InfoText::from(std::string_view("a\0b", 3));
    expect_error(encode(i, out), ErrorCode::kFieldOutOfRange, "InfoReply.firmware_version", 10);
    i = golden_info();
    i.capabilities = 1U << 7;
    expect_error(encode(i, out), ErrorCode::kBadMagic, "InfoReply.capabilities", 4);
    Bytes small(41);
    expect_error(encode(golden_info(), small), ErrorCode::kWrongLength, "InfoReply", 41);
    EXPECT_FALSE(InfoText::from(std::string(17, 'a')).has_value());
}

TEST(HidReplyPayload, SessionListGoldenBothWays) {
    EXPECT_EQ(encoded_payload(golden_sessions()), kSessionPayload);
    auto d = decode_session_list(kSessionPayload);
    ASSERT_TRUE(d.ok()) << d.error().message();
    EXPECT_EQ(*d, golden_sessions());
}

TEST(HidReplyPayload, SessionListBounds) {
    for (std::size_t n : {0, 4}) {
        Bytes b = kSessionPayload;
        b.resize(n);
        expect_error(decode_session_list(b), ErrorCode::kWrongLength, "SessionList", n);
    }
    for (std::size_t n : {5, 25, 44, 46}) {  // not 5 + 20 * 2
        Bytes b = kSessionPayload;
        b.resize(n, 0);
        expect_error(decode_session_list(b), ErrorCode::kInconsistent, "SessionList.count", 4);
    }
    Bytes b = kSessionPayload;
    b[2] = 0x01;  // total 1 < start 0 + count 2
    expect_error(decode_session_list(b), ErrorCode::kInconsistent, "SessionList.start_index", 0);
    b = kSessionPayload;
    b[0] = 0x02;  // start 2 + count 2 > 3
    expect_error(decode_session_list(b), ErrorCode::kInconsistent, "SessionList.start_index", 0);
    b[0] = 0x01;  // start 1 + 2 == 3: fine
    EXPECT_TRUE(decode_session_list(b).ok());
    b = kSessionPayload;
    b[5] = 0x00;  // session id 0
    expect_error(decode_session_list(b), ErrorCode::kFieldOutOfRange, "SessionEntry.session_id", 5);
    b = kSessionPayload;
    b[25 + 4] = 0x02;  // kind 2
    expect_error(decode_session_list(b), ErrorCode::kFieldOutOfRange, "SessionEntry.kind", 29);
    b = kSessionPayload;
    b[5 + 5] = 0x03;  // reserved flag bit 1
    expect_error(decode_session_list(b), ErrorCode::kBadMagic, "SessionEntry.flags", 10);
    // Empty list; and count 51 (> 50) refused even with a matching length.
    Bytes empty = {0x00, 0x00, 0x00, 0x00, 0x00};
    EXPECT_EQ(decode_session_list(empty)->count, 0);
    Bytes big(5 + 20 * 51, 0);
    big[2] = 51, big[4] = 51;
    expect_error(decode_session_list(big), ErrorCode::kInconsistent, "SessionList.count", 4);
    // Encoder.
    SessionList l = golden_sessions();
    l.entries[1].session_id = 0;
    Bytes out(1015);
    expect_error(encode(l, out), ErrorCode::kFieldOutOfRange, "SessionEntry.session_id", 25);
    l = golden_sessions();
    l.entries[0].kind = static_cast<SessionKind>(2);
    expect_error(encode(l, out), ErrorCode::kFieldOutOfRange, "SessionEntry.kind", 9);
    l = golden_sessions();
    l.total_sessions = 1;
    expect_error(encode(l, out), ErrorCode::kInconsistent, "SessionList.start_index", 0);
    l = golden_sessions();
    Bytes small(44);
    expect_error(encode(l, small), ErrorCode::kWrongLength, "SessionList", 44);
}

TEST(HidReplyPayload, FetchBlobGoldenBothWays) {
    EXPECT_EQ(encoded_payload(golden_fetch()), kFetchPayload);
    auto d = decode_fetch_blob_reply(kFetchPayload);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(*d, golden_fetch());
    // The golden CRC is the standard check value of "123456789".
    const std::string check = "123456789";
    EXPECT_EQ(crc32(ByteSpan(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())),
              0xCBF43926U);
    for (std::size_t n : {0, 9, 11}) {
        Bytes b = kFetchPayload;
        b.resize(n, 0);
        expect_error(decode_fetch_blob_reply(b), ErrorCode::kWrongLength, "FetchBlobReply", n);
    }
    Bytes small(9);
    expect_error(encode(golden_fetch(), small), ErrorCode::kWrongLength, "FetchBlobReply", 9);
}

// --- the Reply report --------------------------------------------------------

Bytes golden_info_reply_report() {
    Bytes b = {0x03, 0x02, 0x01, 0x01, 0x00,
               0x00, 0x01, 0x2A, 0x00};  // req 0x0102, get-info, ok, 0/1, 42 bytes
    b.insert(b.end(), kInfoPayload.begin(), kInfoPayload.end());
    b.resize(64, 0);
    return b;
}

TEST(HidReply, GoldenInfoReplyBothWays) {
    auto r = make_reply(0x0102, Opcode::kGetInfo, ResultCode::kOk, golden_info());
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(encoded(*r, 64), golden_info_reply_report());
    auto d = decode_reply(golden_info_reply_report());
    ASSERT_TRUE(d.ok()) << d.error().message();
    EXPECT_EQ(*d, *r);
    EXPECT_EQ(*decode_info_reply(d->payload_bytes()), golden_info());
}

TEST(HidReply, GoldenSessionListPartBothWays) {
    Bytes g = {0x03, 0x05, 0x00, 0x08, 0x00,
               0x00, 0x02, 0x2D, 0x00};  // req 5, list-sessions, ok, part 0 of 2, 45
    g.insert(g.end(), kSessionPayload.begin(), kSessionPayload.end());
    g.resize(64, 0);
    auto r = make_reply(5, ResultCode::kOk, golden_sessions(), 0, 2);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(encoded(*r, 64), g);
    auto d = decode_reply(g);
    ASSERT_TRUE(d.ok()) << d.error().message();
    EXPECT_EQ(*d, *r);
    EXPECT_EQ(*decode_session_list(d->payload_bytes()), golden_sessions());
}

TEST(HidReply, GoldenFetchBlobReplyBothWays) {
    const Bytes g = report({0x03, 0xFF, 0xFF, 0x09, 0x00, 0x00, 0x01, 0x0A, 0x00, 0x33, 0x00, 0x40, 0xE2,
                            0x01, 0x00, 0x26, 0x39, 0xF4, 0xCB},
                           1024);
    auto r = make_reply(0xFFFF, Opcode::kFetchBlob, ResultCode::kOk, golden_fetch());
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(encoded(*r, 1024), g);
    EXPECT_EQ(*decode_reply(g), *r);
}

TEST(HidReply, GoldenEmptyErrorReply) {
    // start-tracking refused with bad-state, request id 0x0304.
    const Bytes g = report({0x03, 0x04, 0x03, 0x04, 0x01, 0x00, 0x01, 0x00, 0x00}, 64);
    Reply r;
    r.request_id = 0x0304;
    r.opcode = Opcode::kStartTracking;
    r.result = ResultCode::kBadState;
    EXPECT_EQ(encoded(r, 64), g);
    EXPECT_EQ(*decode_reply(g), r);
}

TEST(HidReply, WrongLengthsAndIdsRefused) {
    for (std::size_t n : test::kBadLengths) {
        Bytes b = golden_info_reply_report();
        b.resize(n, 0);
        expect_error(decode_reply(b), ErrorCode::kWrongLength, "Reply", n);
        Bytes out(n);
        expect_error(encode(Reply{}, out), ErrorCode::kWrongLength, "Reply", n);
    }
    Bytes b = golden_info_reply_report();
    b[0] = 0x02;
    expect_error(decode_reply(b), ErrorCode::kUnknownReport, "Reply.report_id", 0);
}

TEST(HidReply, ResultCodeBounds) {
    Bytes b = report({0x03, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01}, 64);
    for (std::uint8_t code = 0; code <= 10; ++code) {
        b[4] = code;
        auto d = decode_reply(b);
        ASSERT_TRUE(d.ok()) << int{code};
        EXPECT_STRNE(to_string(d->result), "unknown");
    }
    b[4] = 11;
    expect_error(decode_reply(b), ErrorCode::kFieldOutOfRange, "Reply.result", 4);
    b[4] = 0xFF;
    expect_error(decode_reply(b), ErrorCode::kFieldOutOfRange, "Reply.result", 4);
    Reply r;
    r.result = static_cast<ResultCode>(11);
    Bytes out(64);
    expect_error(encode(r, out), ErrorCode::kFieldOutOfRange, "Reply.result", 4);
}

TEST(HidReply, OpcodeEchoRules) {
    Bytes b = report({0x03, 0x00, 0x00, 0x0B, 0x00, 0x00, 0x01}, 64);
    EXPECT_TRUE(decode_reply(b).ok());  // clear-fault, the last opcode
    for (int op : {0x00, 0x0C, 0x10, 0xFF}) {
        b[3] = static_cast<std::uint8_t>(op);
        b[4] = 0x00;  // ok: the opcode must be known
        expect_error(decode_reply(b), ErrorCode::kUnknownOpcode, "Reply.opcode", 3);
        b[4] = 0x03;  // unknown-opcode: any echo allowed
        EXPECT_TRUE(decode_reply(b).ok());
        b[4] = 0x04;  // malformed: any echo allowed
        EXPECT_TRUE(decode_reply(b).ok());
    }
    Reply r;
    r.opcode = static_cast<Opcode>(0x42);
    Bytes out(64);
    expect_error(encode(r, out), ErrorCode::kUnknownOpcode, "Reply.opcode", 3);
    r.result = ResultCode::kUnknownOpcode;
    EXPECT_TRUE(encode(r, out).ok());
    EXPECT_EQ(out[3], 0x42);
}

TEST(HidReply, PartBounds) {
    Bytes b = report({0x03, 0x00, 0x00, 0x08, 0x00, 0xFE, 0xFF}, 64);  // part 254 of 255
    EXPECT_TRUE(decode_reply(b).ok());
    b[5] = 0xFF;  // == count
    expect_error(decode_reply(b), ErrorCode::kInconsistent, "Reply.part_index", 5);
    b[5] = 0x00, b[6] = 0x00;  // count 0
    expect_error(decode_reply(b), ErrorCode::kFieldOutOfRange, "Reply.part_count", 6);
    Reply r;
    r.part_count = 3;
    r.part_index = 3;
    Bytes out(64);
    expect_error(encode(r, out), ErrorCode::kInconsistent, "Reply.part_index", 5);
    r.part_count = 0;
    r.part_index = 0;
    expect_error(encode(r, out), ErrorCode::kFieldOutOfRange, "Reply.part_count", 6);
}

TEST(HidReply, PayloadLengthBounds) {
    // 55 bytes fill a 64-byte report exactly; 56 is refused.
    Bytes b = report({0x03, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01, 55, 0x00}, 64);
    for (std::size_t i = 9; i < 64; ++i) b[i] = static_cast<std::uint8_t>(i);
    auto d = decode_reply(b);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->payload_length, 55);
    EXPECT_EQ(d->payload[54], 63);
    EXPECT_EQ(encoded(*d, 64), b);
    b[7] = 56;
    expect_error(decode_reply(b), ErrorCode::kInconsistent, "Reply.payload_length", 7);
    // 1015 at 1024 bytes; 1016 refused.
    Bytes h = report({0x03, 0x00, 0x00, 0x01, 0x00, 0x00, 0x01, 0xF7, 0x03}, 1024);
    EXPECT_EQ(decode_reply(h)->payload_length, 1015);
    h[7] = 0xF8;
    expect_error(decode_reply(h), ErrorCode::kInconsistent, "Reply.payload_length", 7);
    h[7] = 0xFF, h[8] = 0xFF;
    expect_error(decode_reply(h), ErrorCode::kInconsistent, "Reply.payload_length", 7);
    Reply r;
    r.payload_length = 56;
    Bytes out(64);
    expect_error(encode(r, out), ErrorCode::kInconsistent, "Reply.payload_length", 7);
    Bytes hs(1024);
    EXPECT_TRUE(encode(r, hs).ok());
}

TEST(HidReply, NonZeroPaddingRefused) {
    Bytes b = golden_info_reply_report();
    b[51] = 0x01;  // first byte after the 42-byte payload
    expect_error(decode_reply(b), ErrorCode::kBadMagic, "Reply.padding", 51);
    b = golden_info_reply_report();
    b[63] = 0x01;
    expect_error(decode_reply(b), ErrorCode::kBadMagic, "Reply.padding", 63);
}

TEST(HidReply, MakeReplyRefusesOversizedPayloadAtFullSpeed) {
    SessionList l;
    l.count = 3;  // 65 bytes: more than a 64-byte report holds
    l.total_sessions = 3;
    for (std::size_t i = 0; i < 3; ++i) l.entries[i].session_id = static_cast<std::uint32_t>(i + 1);
    auto r = make_reply(1, ResultCode::kOk, l, 0, 1);
    ASSERT_TRUE(r.ok());
    Bytes out(64);
    expect_error(encode(*r, out), ErrorCode::kInconsistent, "Reply.payload_length", 7);
    Bytes hs(1024);
    EXPECT_TRUE(encode(*r, hs).ok());
    EXPECT_EQ(session_entries_per_reply(ReportSize::kFullSpeed), 2U);
    EXPECT_EQ(session_entries_per_reply(ReportSize::kHighSpeed), 50U);
}

}  // namespace
}  // namespace emask::protocol::hid
