// Command (docs/protocol.md §1.8): a golden vector per opcode, both ways, and
// the bounds of every argument.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "emask/protocol/hid/command.hpp"
#include "emask/protocol/hid/status.hpp"
#include "test_util.hpp"

namespace emask::protocol::hid {
namespace {

using test::Bytes;
using test::encoded;
using test::expect_error;
using test::report;

struct Golden {
    const char* name;
    Command command;
    Bytes bytes;  // the first bytes; the rest of the 64-byte report is zero
};

SetSpots golden_set_spots() {
    SetSpots s;
    s.first_index = 6;
    s.total = 8;
    s.count = 2;
    s.seeds[0] = SeedSpot{6, 102656, -512};  // x 100.25 px, y -0.5 px
    s.seeds[1] = SeedSpot{7, 0, 1};          // x 0, y 1/1024 px
    return s;
}

std::vector<Golden> goldens() {
    return {
        {"get-info", {0x0102, GetInfo{}}, {0x10, 0x02, 0x01, 0x01}},
        {"get-status", {0x0102, GetStatus{}}, {0x10, 0x02, 0x01, 0x02}},
        {"start-scan",
         {0x0102, StartScan{3600, 36000, scan_option::kHomeFirst | scan_option::kPhotoStills}},
         {0x10, 0x02, 0x01, 0x03, 0x10, 0x0E, 0xA0, 0x8C, 0x00, 0x00, 0x03, 0x00}},
        {"start-tracking",
         {0x0102, StartTracking{120, 500, 72, SeedMode::kListed, 64}},
         {0x10, 0x02, 0x01, 0x04, 0x78, 0x00, 0xF4, 0x01, 0x00, 0x00, 0x48, 0x00, 0x01, 0x40, 0x00}},
        {"set-spots", {0x0102, golden_set_spots()}, {0x10, 0x02, 0x01, 0x05, 0x06, 0x00, 0x08, 0x00, 0x02,  //
                                                     0x06, 0x00, 0x00, 0x91, 0x01, 0x00, 0xFE, 0xFF,        //
                                                     0x07, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00}},
        {"stop", {0x0102, Stop{}}, {0x10, 0x02, 0x01, 0x06}},
        {"set-light",
         {0x0102, SetLight{LightChannel::kLine, true, 750, StrobeMode::kStrobe, 200}},
         {0x10, 0x02, 0x01, 0x07, 0x02, 0x01, 0xEE, 0x02, 0x01, 0xC8, 0x00, 0x00, 0x00}},
        {"list-sessions", {0x0102, ListSessions{10}}, {0x10, 0x02, 0x01, 0x08, 0x0A, 0x00}},
        {"fetch-blob",
         {0x0102, FetchBlob{0x01020304, 0x00010000, *BlobName::from("panorama.png")}},
         {0x10, 0x02, 0x01, 0x09, 0x04, 0x03, 0x02, 0x01, 0x00, 0x00, 0x01, 0x00,  //
          'p',  'a',  'n',  'o',  'r',  'a',  'm',  'a',  '.',  'p',  'n',  'g'}},
        {"delete-session", {0x0102, DeleteSession{42}}, {0x10, 0x02, 0x01, 0x0A, 0x2A, 0x00, 0x00, 0x00}},
        {"clear-fault", {0x0102, ClearFault{fault::kAll}}, {0x10, 0x02, 0x01, 0x0B, 0xFF, 0x0F, 0x00, 0x00}},
    };
}

Bytes padded(const Bytes& head, std::size_t n) {
    Bytes b = head;
    b.resize(n, 0);
    return b;
}

TEST(HidCommand, GoldenEveryOpcodeBothWaysAtBothSizes) {
    const auto all = goldens();
    ASSERT_EQ(all.size(), std::size_t{kLastOpcode});
    for (const Golden& g : all) {
        SCOPED_TRACE(g.name);
        EXPECT_STREQ(to_string(opcode_of(g.command.args)), g.name);
        EXPECT_LE(g.bytes.size(), kMaxCommandBytes);
        for (std::size_t n : {std::size_t{64}, std::size_t{1024}}) {
            const Bytes bytes = padded(g.bytes, n);
            EXPECT_EQ(encoded(g.command, n), bytes);
            auto d = decode_command(bytes);
            ASSERT_TRUE(d.ok()) << d.error().message();
            EXPECT_EQ(*d, g.command);
        }
    }
}

TEST(HidCommand, OpcodeValuesAreFixed) {
    EXPECT_EQ(static_cast<int>(Opcode::kGetInfo), 0x01);
    EXPECT_EQ(static_cast<int>(Opcode::kGetStatus), 0x02);
    EXPECT_EQ(static_cast<int>(Opcode::kStartScan), 0x03);
    EXPECT_EQ(static_cast<int>(Opcode::kStartTracking), 0x04);
    EXPECT_EQ(static_cast<int>(Opcode::kSetSpots), 0x05);
    EXPECT_EQ(static_cast<int>(Opcode::kStop), 0x06);
    EXPECT_EQ(static_cast<int>(Opcode::kSetLight), 0x07);
    EXPECT_EQ(static_cast<int>(Opcode::kListSessions), 0x08);
    EXPECT_EQ(static_cast<int>(Opcode::kFetchBlob), 0x09);
    EXPECT_EQ(static_cast<int>(Opcode::kDeleteSession), 0x0A);
    EXPECT_EQ(static_cast<int>(Opcode::kClearFault), 0x0B);
}

TEST(HidCommand, WrongLengthsAndIdsRefused) {
    for (std::size_t n : test::kBadLengths) {
        Bytes b = padded({0x10, 0x00, 0x00, 0x01}, n);
        if (n > 0) expect_error(decode_command(b), ErrorCode::kWrongLength, "Command", n);
        Bytes out(n);
        expect_error(encode(Command{1, GetInfo{}}, out), ErrorCode::kWrongLength, "Command", n);
    }
    expect_error(decode_command({}), ErrorCode::kWrongLength, "Command", 0);
    for (int id : {0x00, 0x01, 0x02, 0x03, 0x04, 0x11, 0xFF}) {
        Bytes b = padded({static_cast<std::uint8_t>(id), 0x00, 0x00, 0x01}, 64);
        expect_error(decode_command(b), ErrorCode::kUnknownReport, "Command.report_id", 0);
    }
}

TEST(HidCommand, UnknownOpcodesRefused) {
    for (int op = 0; op < 256; ++op) {
        Bytes b = padded({0x10, 0x00, 0x00, static_cast<std::uint8_t>(op)}, 64);
        if (op >= 0x01 && op <= 0x0B) continue;
        expect_error(decode_command(b), ErrorCode::kUnknownOpcode, "Command.opcode", 3);
    }
    // A zero-filled output report is not a command.
    expect_error(decode_command(padded({0x10}, 64)), ErrorCode::kUnknownOpcode, "Command.opcode", 3);
}

TEST(HidCommand, PaddingAfterArgumentsRefused) {
    for (const Golden& g : goldens()) {
        SCOPED_TRACE(g.name);
        for (std::size_t n : {std::size_t{64}, std::size_t{1024}}) {
            // The name field of fetch-blob is 32 bytes whatever the name's length.
            const std::size_t end = opcode_of(g.command.args) == Opcode::kFetchBlob ? 44 : g.bytes.size();
            for (std::size_t at : {end, n - 1}) {
                Bytes b = padded(g.bytes, n);
                b[at] = 0x01;
                expect_error(decode_command(b), ErrorCode::kBadMagic, "Command.padding", at);
            }
        }
    }
}

// Decoding a command built from `head` (64 bytes) must fail as given.
void expect_refused(const Bytes& head, ErrorCode code, const char* field, std::size_t offset) {
    expect_error(decode_command(padded(head, 64)), code, field, offset);
}
void expect_accepted(const Bytes& head) {
    auto d = decode_command(padded(head, 64));
    ASSERT_TRUE(d.ok()) << d.error().message();
    EXPECT_EQ(encoded(*d, 64), padded(head, 64));
}
template <typename Args>
void expect_encode_refused(const Args& args, ErrorCode code, const char* field, std::size_t offset) {
    Bytes out(64);
    expect_error(encode(Command{0, args}, out), code, field, offset);
}

TEST(HidCommand, StartScanBounds) {
    expect_accepted({0x10, 0, 0, 0x03, 0x01, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00});  // minima
    expect_accepted({0x10, 0, 0, 0x03, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x07, 0x00});  // maxima
    expect_refused({0x10, 0, 0, 0x03, 0x00, 0x00, 0x01}, ErrorCode::kFieldOutOfRange, "StartScan.columns", 4);
    expect_refused({0x10, 0, 0, 0x03, 0x01, 0x00, 0x00}, ErrorCode::kFieldOutOfRange,
                   "StartScan.spin_speed_mdeg_per_s", 6);
    expect_refused({0x10, 0, 0, 0x03, 0x01, 0x00, 0x01, 0, 0, 0, 0x08, 0x00}, ErrorCode::kBadMagic,
                   "StartScan.options", 10);
    expect_refused({0x10, 0, 0, 0x03, 0x01, 0x00, 0x01, 0, 0, 0, 0x00, 0x80}, ErrorCode::kBadMagic,
                   "StartScan.options", 10);
    expect_encode_refused(StartScan{0, 1, 0}, ErrorCode::kFieldOutOfRange, "StartScan.columns", 4);
    expect_encode_refused(StartScan{1, 0, 0}, ErrorCode::kFieldOutOfRange, "StartScan.spin_speed_mdeg_per_s",
                          6);
    expect_encode_refused(StartScan{1, 1, 0x08}, ErrorCode::kBadMagic, "StartScan.options", 10);
}

TEST(HidCommand, StartTrackingBounds) {
    expect_accepted({0x10, 0, 0, 0x04, 0x01, 0x00, 0x01, 0, 0, 0, 0x01, 0x00, 0x00, 0x01, 0x00});
    expect_accepted({0x10, 0, 0, 0x04, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x01, 0xFF, 0xFF});
    const Bytes ok = {0x10, 0, 0, 0x04, 0x01, 0x00, 0x01, 0, 0, 0, 0x01, 0x00, 0x00, 0x01, 0x00};
    Bytes b = ok;
    b[4] = 0;
    expect_refused(b, ErrorCode::kFieldOutOfRange, "StartTracking.frame_rate_hz", 4);
    b = ok;
    b[6] = 0;
    expect_refused(b, ErrorCode::kFieldOutOfRange, "StartTracking.exposure_us", 6);
    b = ok;
    b[10] = 0;
    expect_refused(b, ErrorCode::kFieldOutOfRange, "StartTracking.spot_size_q4_px", 10);
    b = ok;
    b[12] = 2;
    expect_refused(b, ErrorCode::kFieldOutOfRange, "StartTracking.seed_mode", 12);
    b = ok;
    b[13] = 0;
    expect_refused(b, ErrorCode::kFieldOutOfRange, "StartTracking.max_spots", 13);
    expect_encode_refused(StartTracking{0, 1, 1, SeedMode::kAuto, 1}, ErrorCode::kFieldOutOfRange,
                          "StartTracking.frame_rate_hz", 4);
    expect_encode_refused(StartTracking{1, 1, 1, static_cast<SeedMode>(2), 1}, ErrorCode::kFieldOutOfRange,
                          "StartTracking.seed_mode", 12);
    expect_encode_refused(StartTracking{1, 1, 1, SeedMode::kAuto, 0}, ErrorCode::kFieldOutOfRange,
                          "StartTracking.max_spots", 13);
}

TEST(HidCommand, SetSpotsBounds) {
    // Clearing the list.
    expect_accepted({0x10, 0, 0, 0x05, 0x00, 0x00, 0x00, 0x00, 0x00});
    expect_refused({0x10, 0, 0, 0x05, 0x01, 0x00, 0x00, 0x00, 0x00}, ErrorCode::kInconsistent,
                   "SetSpots.first_index", 4);
    expect_refused({0x10, 0, 0, 0x05, 0x00, 0x00, 0x00, 0x00, 0x01}, ErrorCode::kInconsistent,
                   "SetSpots.count", 8);
    // count 0 with a non-empty list.
    expect_refused({0x10, 0, 0, 0x05, 0x00, 0x00, 0x05, 0x00, 0x00}, ErrorCode::kInconsistent,
                   "SetSpots.count", 8);
    // The last seed of a list: first 65534 + 1 == total 65535.
    expect_accepted(
        {0x10, 0, 0, 0x05, 0xFE, 0xFF, 0xFF, 0xFF, 0x01, 0xFF, 0xFF, 0x00, 0x00, 0x80, 0xFF, 0xFF, 0x7F});
    expect_refused({0x10, 0, 0, 0x05, 0xFF, 0xFF, 0xFF, 0xFF, 0x01}, ErrorCode::kInconsistent,
                   "SetSpots.first_index", 4);
    // 6 seeds fill a 64-byte report (9 + 48 = 57); 7 are refused there but fit 1024 bytes.
    Bytes six = {0x10, 0, 0, 0x05, 0x00, 0x00, 0x06, 0x00, 0x06};
    six.resize(9 + 6 * 8, 0);
    expect_accepted(six);
    Bytes seven = {0x10, 0, 0, 0x05, 0x00, 0x00, 0x07, 0x00, 0x07};
    expect_refused(seven, ErrorCode::kInconsistent, "SetSpots.count", 8);
    EXPECT_TRUE(decode_command(padded(seven, 1024)).ok());
    // 126 at 1024 bytes; 127 refused.
    Bytes hs = padded({0x10, 0, 0, 0x05, 0x00, 0x00, 126, 0x00, 126}, 1024);
    EXPECT_TRUE(decode_command(hs).ok());
    hs[6] = 127, hs[8] = 127;
    expect_error(decode_command(hs), ErrorCode::kInconsistent, "SetSpots.count", 8);
    // Encoder: coordinates outside 24 bits.
    SetSpots s = golden_set_spots();
    s.seeds[1].x_q10_px = kCoordMaxQ10 + 1;
    expect_encode_refused(s, ErrorCode::kFieldOutOfRange, "SeedSpot.x", 17 + 2);
    s = golden_set_spots();
    s.seeds[0].y_q10_px = kCoordMinQ10 - 1;
    expect_encode_refused(s, ErrorCode::kFieldOutOfRange, "SeedSpot.y", 9 + 5);
    s = golden_set_spots();
    s.count = 7;
    expect_encode_refused(s, ErrorCode::kInconsistent, "SetSpots.count", 8);
    s = golden_set_spots();
    s.first_index = 7;  // 7 + 2 > 8
    expect_encode_refused(s, ErrorCode::kInconsistent, "SetSpots.first_index", 4);
}

TEST(HidCommand, SetLightBounds) {
    expect_accepted({0x10, 0, 0, 0x07, 0x00, 0x00, 0x00, 0x00, 0x00, 0, 0, 0, 0});  // coax off
    expect_accepted({0x10, 0, 0, 0x07, 0x02, 0x01, 0xE8, 0x03, 0x02, 0, 0, 0, 0});  // 1000, continuous
    expect_accepted({0x10, 0, 0, 0x07, 0x01, 0x01, 0xE8, 0x03, 0x01, 0xFF, 0xFF, 0xFF, 0xFF});  // strobe max
    expect_accepted({0x10, 0, 0, 0x07, 0x01, 0x01, 0xE8, 0x03, 0x01, 0x01, 0x00, 0x00, 0x00});  // strobe 1 us
    expect_refused({0x10, 0, 0, 0x07, 0x03}, ErrorCode::kFieldOutOfRange, "SetLight.channel", 4);
    expect_refused({0x10, 0, 0, 0x07, 0x00, 0x02}, ErrorCode::kFieldOutOfRange, "SetLight.enable", 5);
    expect_refused({0x10, 0, 0, 0x07, 0x00, 0x01, 0xE9, 0x03}, ErrorCode::kFieldOutOfRange,
                   "SetLight.intensity_permille", 6);
    expect_refused({0x10, 0, 0, 0x07, 0x00, 0x01, 0x00, 0x00, 0x03}, ErrorCode::kFieldOutOfRange,
                   "SetLight.strobe_mode", 8);
    expect_refused({0x10, 0, 0, 0x07, 0x00, 0x01, 0x00, 0x00, 0x01, 0, 0, 0, 0}, ErrorCode::kInconsistent,
                   "SetLight.strobe_width_us", 9);
    expect_refused({0x10, 0, 0, 0x07, 0x00, 0x01, 0x00, 0x00, 0x00, 1, 0, 0, 0}, ErrorCode::kInconsistent,
                   "SetLight.strobe_width_us", 9);
    expect_refused({0x10, 0, 0, 0x07, 0x00, 0x01, 0x00, 0x00, 0x02, 0, 0, 0, 0x80}, ErrorCode::kInconsistent,
                   "SetLight.strobe_width_us", 9);
    expect_encode_refused(SetLight{static_cast<LightChannel>(3), true, 0, StrobeMode::kNone, 0},
                          ErrorCode::kFieldOutOfRange, "SetLight.channel", 4);
    expect_encode_refused(SetLight{LightChannel::kCoax, true, 1001, StrobeMode::kNone, 0},
                          ErrorCode::kFieldOutOfRange, "SetLight.intensity_permille", 6);
    expect_encode_refused(SetLight{LightChannel::kCoax, true, 0, static_cast<StrobeMode>(3), 0},
                          ErrorCode::kFieldOutOfRange, "SetLight.strobe_mode", 8);
    expect_encode_refused(SetLight{LightChannel::kCoax, true, 0, StrobeMode::kStrobe, 0},
                          ErrorCode::kInconsistent, "SetLight.strobe_width_us", 9);
}

TEST(HidCommand, ListSessionsBounds) {
    expect_accepted({0x10, 0, 0, 0x08, 0x00, 0x00});
    expect_accepted({0x10, 0, 0, 0x08, 0xFF, 0xFF});
}

TEST(HidCommand, FetchBlobBounds) {
    const Bytes head = {0x10, 0, 0, 0x09, 0x01, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0xFF};
    auto with_name = [&](std::string_view name) {
        Bytes b = head;
        b.insert(b.end(), name.begin(), name.end());
        return b;
    };
    expect_accepted(with_name("a"));
    expect_accepted(with_name(std::string(32, 'Z')));  // 32 chars: no NUL at all
    expect_accepted(with_name("session-01_raw.v2.bin"));
    expect_refused(head, ErrorCode::kFieldOutOfRange, "FetchBlob.name", 12);  // empty
    expect_refused(with_name(".hidden"), ErrorCode::kFieldOutOfRange, "FetchBlob.name", 12);
    expect_refused(with_name("../etc"), ErrorCode::kFieldOutOfRange, "FetchBlob.name", 12);
    expect_refused(with_name("a/b"), ErrorCode::kFieldOutOfRange, "FetchBlob.name", 12);
    expect_refused(with_name("a b"), ErrorCode::kFieldOutOfRange, "FetchBlob.name", 12);
    expect_refused(with_name(std::string_view("ab\0c", 4)), ErrorCode::kBadMagic, "FetchBlob.name", 15);
    Bytes b = with_name("x");
    b[0 + 4] = 0;  // session 0
    expect_refused(b, ErrorCode::kFieldOutOfRange, "FetchBlob.session_id", 4);
    expect_encode_refused(FetchBlob{0, 0, *BlobName::from("a")}, ErrorCode::kFieldOutOfRange,
                          "FetchBlob.session_id", 4);
    expect_encode_refused(FetchBlob{1, 0, BlobName{}}, ErrorCode::kFieldOutOfRange, "FetchBlob.name", 12);
    expect_encode_refused(FetchBlob{1, 0, *BlobName::from("a/b")}, ErrorCode::kFieldOutOfRange,
                          "FetchBlob.name", 12);
    EXPECT_FALSE(BlobName::from(std::string(33, 'a')).has_value());
    EXPECT_TRUE(is_valid_blob_name(std::string(32, 'a')));
    EXPECT_FALSE(is_valid_blob_name(std::string(33, 'a')));
}

TEST(HidCommand, DeleteSessionBounds) {
    expect_accepted({0x10, 0, 0, 0x0A, 0x01, 0x00, 0x00, 0x00});
    expect_accepted({0x10, 0, 0, 0x0A, 0xFF, 0xFF, 0xFF, 0xFF});
    expect_refused({0x10, 0, 0, 0x0A, 0x00, 0x00, 0x00, 0x00}, ErrorCode::kFieldOutOfRange,
                   "DeleteSession.session_id", 4);
    expect_encode_refused(DeleteSession{0}, ErrorCode::kFieldOutOfRange, "DeleteSession.session_id", 4);
}

TEST(HidCommand, ClearFaultBounds) {
    expect_accepted({0x10, 0, 0, 0x0B, 0x00, 0x00, 0x00, 0x00});
    expect_accepted({0x10, 0, 0, 0x0B, 0xFF, 0x0F, 0x00, 0x00});
    expect_refused({0x10, 0, 0, 0x0B, 0x00, 0x10, 0x00, 0x00}, ErrorCode::kBadMagic, "ClearFault.mask", 4);
    expect_refused({0x10, 0, 0, 0x0B, 0x00, 0x00, 0x00, 0x80}, ErrorCode::kBadMagic, "ClearFault.mask", 4);
    expect_encode_refused(ClearFault{1U << 12}, ErrorCode::kBadMagic, "ClearFault.mask", 4);
}

TEST(HidCommand, RequestIdExtremes) {
    for (std::uint16_t id : {std::uint16_t{0}, std::uint16_t{0xFFFF}}) {
        const Bytes b =
            padded({0x10, static_cast<std::uint8_t>(id), static_cast<std::uint8_t>(id >> 8), 0x06}, 64);
        EXPECT_EQ(encoded(Command{id, Stop{}}, 64), b);
        EXPECT_EQ(decode_command(b)->request_id, id);
    }
}

}  // namespace
}  // namespace emask::protocol::hid
