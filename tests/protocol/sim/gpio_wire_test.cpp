// Golden bytes from docs/sim/gpio.md, written by hand (not by the encoder).
#include "emask/protocol/sim/gpio_wire.hpp"

#include <gtest/gtest.h>

#include <string_view>
#include <vector>

namespace emask::protocol::sim {
namespace {

using Bytes = std::vector<std::uint8_t>;

// A text field as the doc describes it: the characters, then NUL padding.
Bytes text(std::string_view s, std::size_t field_bytes) {
    Bytes out(s.begin(), s.end());
    out.resize(field_bytes, 0);
    return out;
}

Bytes cat(std::initializer_list<Bytes> parts) {
    Bytes out;
    for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
    return out;
}

template <std::size_t N>
Bytes vec(const std::array<std::uint8_t, N>& a) {
    return Bytes(a.begin(), a.end());
}

template <typename T>
T decode_as(const Bytes& b) {
    auto r = decode_gpio_message(b);
    EXPECT_TRUE(r) << (r ? "" : r.error().message());
    if (!r) return T{};
    EXPECT_TRUE(std::holds_alternative<T>(*r));
    return std::holds_alternative<T>(*r) ? std::get<T>(*r) : T{};
}

const Bytes kChipInfoRequest{0x01, 0, 0, 0, 0x78, 0x56, 0x34, 0x12};
const Bytes kChipInfoReply =
    cat({{0x81, 0, 0, 0, 0x78, 0x56, 0x34, 0x12}, text("simgpio0", 32), text("emask-sim", 32), {8, 0, 0, 0}});
const Bytes kLineInfoRequest{0x02, 0, 5, 0, 7, 0, 0, 0};
const Bytes kLineInfoReply =
    cat({{0x82, 0, 2, 0, 9, 0, 0, 0, 0, 0x0B, 3, 0}, text("STROBE", 32), text("emaskd", 32)});
const Bytes kLineRequestByName =
    cat({{0x03, 0, 0xFF, 0xFF, 1, 0, 0, 0, 0x06, 2, 0, 0}, text("ESTOP", 32), text("emaskd", 32)});
const Bytes kLineReplyBusy =
    cat({{0x83, 0, 0, 0, 1, 0, 0, 0, 2, 1, 0, 0, 0, 0, 0, 0}, text("other-tool", 64)});
const Bytes kSetValue{0x04, 0, 2, 0, 0x10, 0, 0, 0, 0xEF, 0xBE, 0xAD, 0xDE, 1, 0, 0, 0};
const Bytes kGetValue{0x05, 0, 3, 0, 0x11, 0, 0, 0, 4, 0, 0, 0};
const Bytes kRelease{0x06, 0, 3, 0, 0x12, 0, 0, 0, 4, 0, 0, 0};
const Bytes kSetReply{0x84, 0, 2, 0, 0x10, 0, 0, 0, 0, 1, 0, 0};
const Bytes kEdgeEvent{0x90, 0, 1, 0, 3,    0,    0,    0,    2,    0,    0,    0,
                       0,    0, 0, 0, 0xEF, 0xCD, 0xAB, 0x89, 0x67, 0x45, 0x23, 0x01};

TEST(SimGpioWire, EncodesTheDocumentedBytes) {
    EXPECT_EQ(vec(encode_gpio(GpioChipInfoRequest{0x12345678})), kChipInfoRequest);
    EXPECT_EQ(vec(encode_gpio(GpioChipInfoReply{0x12345678, "simgpio0", "emask-sim", 8})), kChipInfoReply);
    EXPECT_EQ(vec(encode_gpio(GpioLineInfoRequest{7, 5})), kLineInfoRequest);

    GpioLineInfoReply info;
    info.request_id = 9;
    info.offset = 2;
    info.used = true;
    info.output = true;
    info.edge_events = true;
    info.bias = GpioWireBias::kPullDown;
    info.name = "STROBE";
    info.consumer = "emaskd";
    EXPECT_EQ(vec(encode_gpio(info)), kLineInfoReply);

    GpioLineRequest req;
    req.request_id = 1;
    req.name = "ESTOP";
    req.edge_events = true;
    req.active_low = true;
    req.bias = GpioWireBias::kPullUp;
    req.consumer = "emaskd";
    EXPECT_EQ(vec(encode_gpio(req)), kLineRequestByName);

    GpioLineReply busy;
    busy.request_id = 1;
    busy.status = GpioStatus::kBusy;
    busy.level_high = true;
    busy.text = "other-tool";
    EXPECT_EQ(vec(encode_gpio(busy)), kLineReplyBusy);

    EXPECT_EQ(vec(encode_gpio(GpioSetValue{0x10, 2, 0xDEADBEEF, true})), kSetValue);
    EXPECT_EQ(vec(encode_gpio(GpioGetValue{0x11, 3, 4})), kGetValue);
    EXPECT_EQ(vec(encode_gpio(GpioRelease{0x12, 3, 4})), kRelease);
    EXPECT_EQ(vec(encode_gpio(GpioValueReply{GpioMessageType::kSetReply, 0x10, 2, GpioStatus::kOk, true})),
              kSetReply);
    EXPECT_EQ(vec(encode_gpio(GpioEdgeEvent{3, 1, GpioWireEdge::kFalling, 0x0123456789ABCDEFULL})),
              kEdgeEvent);
}

TEST(SimGpioWire, DecodesTheDocumentedBytes) {
    EXPECT_EQ(decode_as<GpioChipInfoRequest>(kChipInfoRequest).request_id, 0x12345678U);

    const auto chip = decode_as<GpioChipInfoReply>(kChipInfoReply);
    EXPECT_EQ(chip.request_id, 0x12345678U);
    EXPECT_EQ(chip.name, "simgpio0");
    EXPECT_EQ(chip.label, "emask-sim");
    EXPECT_EQ(chip.line_count, 8U);

    const auto line_info_req = decode_as<GpioLineInfoRequest>(kLineInfoRequest);
    EXPECT_EQ(line_info_req.offset, 5U);
    EXPECT_EQ(line_info_req.request_id, 7U);

    const auto info = decode_as<GpioLineInfoReply>(kLineInfoReply);
    EXPECT_EQ(info.offset, 2U);
    EXPECT_EQ(info.status, GpioStatus::kOk);
    EXPECT_TRUE(info.used);
    EXPECT_TRUE(info.output);
    EXPECT_FALSE(info.active_low);
    EXPECT_TRUE(info.edge_events);
    EXPECT_EQ(info.bias, GpioWireBias::kPullDown);
    EXPECT_EQ(info.name, "STROBE");
    EXPECT_EQ(info.consumer, "emaskd");

    const auto req = decode_as<GpioLineRequest>(kLineRequestByName);
    EXPECT_EQ(req.offset, kGpioOffsetByName);
    EXPECT_EQ(req.name, "ESTOP");
    EXPECT_FALSE(req.output);
    EXPECT_TRUE(req.edge_events);
    EXPECT_TRUE(req.active_low);
    EXPECT_FALSE(req.initial_high);
    EXPECT_EQ(req.bias, GpioWireBias::kPullUp);
    EXPECT_EQ(req.consumer, "emaskd");

    const auto busy = decode_as<GpioLineReply>(kLineReplyBusy);
    EXPECT_EQ(busy.status, GpioStatus::kBusy);
    EXPECT_TRUE(busy.level_high);
    EXPECT_EQ(busy.handle, 0U);
    EXPECT_EQ(busy.text, "other-tool");

    const auto set = decode_as<GpioSetValue>(kSetValue);
    EXPECT_EQ(set.handle, 0xDEADBEEFU);
    EXPECT_EQ(set.offset, 2U);
    EXPECT_TRUE(set.level_high);

    EXPECT_EQ(decode_as<GpioGetValue>(kGetValue).handle, 4U);
    EXPECT_EQ(decode_as<GpioRelease>(kRelease).request_id, 0x12U);

    const auto set_reply = decode_as<GpioValueReply>(kSetReply);
    EXPECT_EQ(set_reply.type, GpioMessageType::kSetReply);
    EXPECT_EQ(set_reply.status, GpioStatus::kOk);
    EXPECT_TRUE(set_reply.level_high);

    const auto ev = decode_as<GpioEdgeEvent>(kEdgeEvent);
    EXPECT_EQ(ev.sequence, 3U);
    EXPECT_EQ(ev.offset, 1U);
    EXPECT_EQ(ev.edge, GpioWireEdge::kFalling);
    EXPECT_EQ(ev.timestamp_us, 0x0123456789ABCDEFULL);
}

TEST(SimGpioWire, LongTextIsCutAtTheFieldSize) {
    GpioLineRequest req;
    req.offset = 0;
    req.consumer = std::string(40, 'c');
    const auto bytes = encode_gpio(req);
    EXPECT_EQ(bytes[44 + 30], 'c');
    EXPECT_EQ(bytes[44 + 31], 0);  // the terminating NUL always fits
    const auto back = decode_as<GpioLineRequest>(vec(bytes));
    EXPECT_EQ(back.consumer, std::string(31, 'c'));
}

struct BadCase {
    const char* what;
    Bytes bytes;
    ErrorCode code;
    std::size_t offset;
};

Bytes with(Bytes b, std::size_t at, std::uint8_t v) {
    b[at] = v;
    return b;
}

TEST(SimGpioWire, RefusesMalformedRecordsNamingTheField) {
    const std::vector<BadCase> cases{
        {"empty", {}, ErrorCode::kWrongLength, 0},
        {"unknown type", with(kGetValue, 0, 0x07), ErrorCode::kUnknownOpcode, 0},
        {"unknown reply type", with(kGetValue, 0, 0x87), ErrorCode::kUnknownOpcode, 0},
        {"short", Bytes(kGetValue.begin(), kGetValue.end() - 1), ErrorCode::kWrongLength, 11},
        {"long", cat({kGetValue, {0}}), ErrorCode::kWrongLength, 12},
        {"reserved header byte", with(kGetValue, 1, 1), ErrorCode::kBadMagic, 1},
        {"chip info with an offset", with(kChipInfoRequest, 2, 1), ErrorCode::kFieldOutOfRange, 2},
        {"set level 2", with(kSetValue, 12, 2), ErrorCode::kFieldOutOfRange, 12},
        {"set reserved", with(kSetValue, 15, 1), ErrorCode::kBadMagic, 15},
        {"reply status 4", with(kSetReply, 8, 4), ErrorCode::kFieldOutOfRange, 8},
        {"edge 0", with(kEdgeEvent, 8, 0), ErrorCode::kFieldOutOfRange, 8},
        {"edge 3", with(kEdgeEvent, 8, 3), ErrorCode::kFieldOutOfRange, 8},
        {"edge reserved", with(kEdgeEvent, 12, 1), ErrorCode::kBadMagic, 12},
        {"request flag bit 4", with(kLineRequestByName, 8, 0x16), ErrorCode::kBadMagic, 8},
        {"request bias 4", with(kLineRequestByName, 9, 4), ErrorCode::kFieldOutOfRange, 9},
        // name field: "ESTOP\0" then a stray byte in the padding
        {"junk after NUL", with(kLineRequestByName, 12 + 6, 'x'), ErrorCode::kBadMagic, 18},
        {"control char in name", with(kLineRequestByName, 12 + 1, '\n'), ErrorCode::kFieldOutOfRange, 13},
        {"unterminated consumer",
         cat({Bytes(kLineRequestByName.begin(), kLineRequestByName.begin() + 44), Bytes(32, 'a')}),
         ErrorCode::kFieldOutOfRange, 75},
        {"line reply level 2", with(kLineReplyBusy, 9, 2), ErrorCode::kFieldOutOfRange, 9},
        {"line info flags", with(kLineInfoReply, 9, 0x1B), ErrorCode::kBadMagic, 9},
    };
    for (const BadCase& c : cases) {
        auto r = decode_gpio_message(c.bytes);
        ASSERT_FALSE(r) << c.what;
        EXPECT_EQ(r.error().code, c.code) << c.what << ": " << r.error().message();
        EXPECT_EQ(r.error().offset, c.offset) << c.what << ": " << r.error().message();
    }
}

TEST(SimGpioWire, EveryTypeRoundTripsAtItsDocumentedLength) {
    // The length table of docs/sim/gpio.md, checked against the encoder.
    EXPECT_EQ(encode_gpio(GpioChipInfoRequest{}).size(), 8U);
    EXPECT_EQ(encode_gpio(GpioChipInfoReply{}).size(), 76U);
    EXPECT_EQ(encode_gpio(GpioLineInfoRequest{}).size(), 8U);
    EXPECT_EQ(encode_gpio(GpioLineInfoReply{}).size(), 76U);
    EXPECT_EQ(encode_gpio(GpioLineRequest{}).size(), 76U);
    EXPECT_EQ(encode_gpio(GpioLineReply{}).size(), 80U);
    EXPECT_EQ(encode_gpio(GpioSetValue{}).size(), 16U);
    EXPECT_EQ(encode_gpio(GpioGetValue{}).size(), 12U);
    EXPECT_EQ(encode_gpio(GpioRelease{}).size(), 12U);
    EXPECT_EQ(encode_gpio(GpioValueReply{}).size(), 12U);
    EXPECT_EQ(encode_gpio(GpioEdgeEvent{}).size(), 24U);
    const auto release_reply =
        vec(encode_gpio(GpioValueReply{GpioMessageType::kReleaseReply, 5, 1, GpioStatus::kInvalid, false}));
    EXPECT_EQ(release_reply, (Bytes{0x86, 0, 1, 0, 5, 0, 0, 0, 3, 0, 0, 0}));
    const auto back = decode_as<GpioValueReply>(release_reply);
    EXPECT_EQ(back.type, GpioMessageType::kReleaseReply);
    EXPECT_EQ(back.status, GpioStatus::kInvalid);
}

}  // namespace
}  // namespace emask::protocol::sim
