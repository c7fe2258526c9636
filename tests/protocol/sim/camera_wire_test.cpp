// Golden bytes from docs/sim/camera.md, written by hand (never by the encoder).
#include "emask/protocol/sim/camera_wire.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace emask::protocol::sim {
namespace {

using Bytes = std::vector<std::uint8_t>;

template <typename F>
Bytes encoded(F&& encode) {
    CameraRecord buf{};
    const std::size_t n = encode(std::span<std::uint8_t>(buf));
    return Bytes(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
}

// 640x480 rgb888, exposure 5000 us, gain 2.5, 10000 us frames, 4 buffers.
const Bytes kConfigureGolden{
    0x03, 0x00, 0x00, 0x00,                          // header: Configure
    0x80, 0x02, 0x00, 0x00, 0xe0, 0x01, 0x00, 0x00,  // width 640, height 480
    0x02, 0x03, 0x00, 0x00,                          // rgb888, flags exposure|gain, reserved
    0x10, 0x27, 0x00, 0x00,                          // frame_duration_us 10000
    0x88, 0x13, 0x00, 0x00,                          // exposure_us 5000
    0xc4, 0x09, 0x00, 0x00,                          // gain_milli 2500
    0x04, 0x00, 0x00, 0x00,                          // buffer_count 4
};

CameraConfigBody configure_body() {
    CameraConfigBody b;
    b.width_px = 640;
    b.height_px = 480;
    b.format = SimPixelFormat::kRgb888;
    b.has_exposure = true;
    b.has_gain = true;
    b.frame_duration_us = 10000;
    b.exposure_us = 5000;
    b.gain_milli = 2500;
    b.buffer_count = 4;
    return b;
}

TEST(SimCameraWire, ConfigureMatchesTheDocumentedBytes) {
    EXPECT_EQ(encoded([](auto out) {
                  return encode_camera_config_request(CameraMsg::kConfigure, configure_body(), out);
              }),
              kConfigureGolden);
    auto d = decode_camera_config_request(kConfigureGolden);
    ASSERT_TRUE(d) << d.error().message();
    EXPECT_EQ(*d, configure_body());
}

TEST(SimCameraWire, ConfigRequestWithoutExposureOrGainCarriesZeros) {
    CameraConfigBody b;
    b.exposure_us = 777;  // ignored: has_exposure is false
    const Bytes golden{0x02, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x01, 0, 0, 0,
                       0,    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,    0, 0, 0};
    EXPECT_EQ(encoded([&](auto out) { return encode_camera_config_request(CameraMsg::kValidate, b, out); }),
              golden);
}

TEST(SimCameraWire, ConfigRequestDecodeRefusesMalformedRecords) {
    Bytes b = kConfigureGolden;
    b.pop_back();
    EXPECT_EQ(decode_camera_config_request(b).error().code, ErrorCode::kWrongLength);
    b = kConfigureGolden;
    b[12] = 3;  // no such pixel format
    EXPECT_STREQ(decode_camera_config_request(b).error().field, "CameraConfig.format");
    EXPECT_EQ(decode_camera_config_request(b).error().offset, 12U);
    b = kConfigureGolden;
    b[13] = 0x04;  // unknown flag
    EXPECT_EQ(decode_camera_config_request(b).error().code, ErrorCode::kBadMagic);
    b = kConfigureGolden;
    b[13] = 0x02;  // exposure value without its flag
    EXPECT_EQ(decode_camera_config_request(b).error().code, ErrorCode::kInconsistent);
    b = kConfigureGolden;
    b[2] = 1;
    EXPECT_EQ(decode_camera_config_request(b).error().code, ErrorCode::kBadMagic);
    b = kConfigureGolden;
    b[0] = 0x04;  // a Start record is not a config request
    EXPECT_EQ(decode_camera_config_request(b).error().code, ErrorCode::kUnknownOpcode);
}

TEST(SimCameraWire, SimpleRecordsAreJustTheHeader) {
    EXPECT_EQ(encoded([](auto out) { return encode_camera_simple(CameraMsg::kStart, out); }),
              (Bytes{0x04, 0, 0, 0}));
    EXPECT_EQ(*decode_camera_simple(Bytes{0x05, 0, 0, 0}), CameraMsg::kStop);
    EXPECT_EQ(*decode_camera_simple(Bytes{0x01, 0, 0, 0}), CameraMsg::kGetInfo);
    EXPECT_EQ(decode_camera_simple(Bytes{0x05, 0, 0, 0, 0}).error().code, ErrorCode::kWrongLength);
    EXPECT_EQ(decode_camera_simple(Bytes{0x05, 1, 0, 0}).error().code, ErrorCode::kBadMagic);
    EXPECT_EQ(decode_camera_simple(Bytes{0x07, 0, 0, 0}).error().code, ErrorCode::kUnknownOpcode);
    EXPECT_EQ(peek_camera_type(Bytes{0x42, 0, 0, 0}).error().code, ErrorCode::kUnknownOpcode);
    EXPECT_EQ(peek_camera_type(Bytes{0x86, 0, 0}).error().code, ErrorCode::kWrongLength);
}

TEST(SimCameraWire, SetExposureAndReleaseMatchTheDocumentedBytes) {
    const Bytes set_golden{0x06, 0x01, 0, 0, 0xe8, 0x03, 0, 0, 0x40, 0x1f, 0, 0};  // 1000 us, gain 8.0
    EXPECT_EQ(encoded([](auto out) {
                  return encode_camera_set_exposure({1000, true, 8000}, out);
              }),
              set_golden);
    EXPECT_EQ(*decode_camera_set_exposure(set_golden), (CameraSetExposure{1000, true, 8000}));
    const Bytes no_gain{0x06, 0x00, 0, 0, 0xe8, 0x03, 0, 0, 0, 0, 0, 0};
    EXPECT_EQ(encoded([](auto out) {
                  return encode_camera_set_exposure({1000, false, 8000}, out);
              }),
              no_gain);
    Bytes bad = no_gain;
    bad[8] = 1;  // gain value without its flag
    EXPECT_EQ(decode_camera_set_exposure(bad).error().code, ErrorCode::kInconsistent);

    const Bytes release_golden{0x07, 0, 0, 0, 0x03, 0, 0, 0};
    EXPECT_EQ(encoded([](auto out) { return encode_camera_release(3, out); }), release_golden);
    EXPECT_EQ(*decode_camera_release(release_golden), 3U);
    EXPECT_EQ(decode_camera_release(Bytes{0x07, 0, 0, 0, 3, 0, 0}).error().code, ErrorCode::kWrongLength);
}

TEST(SimCameraWire, FrameReadyMatchesTheDocumentedBytes) {
    CameraFrameReady m;
    m.buffer_index = 2;
    m.sequence = 0x0102030405060708ULL;
    m.start_of_exposure_us = 0x00000012'3456789aULL;
    m.exposure_us = 5000;
    m.gain_milli = 1000;
    m.dropped_before = 3;
    m.bytes_used = 307200;
    const Bytes golden{
        0x86, 0,    0,    0,                             // header
        0x02, 0,    0,    0,                             // buffer 2
        0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // sequence
        0x9a, 0x78, 0x56, 0x34, 0x12, 0x00, 0x00, 0x00,  // start of exposure, us
        0x88, 0x13, 0,    0,                             // exposure 5000 us
        0xe8, 0x03, 0,    0,                             // gain 1.000
        0x03, 0,    0,    0,                             // dropped_before 3
        0x00, 0xb0, 0x04, 0x00,                          // bytes_used 307200
    };
    EXPECT_EQ(encoded([&](auto out) { return encode_camera_frame_ready(m, out); }), golden);
    auto d = decode_camera_frame_ready(golden);
    ASSERT_TRUE(d);
    EXPECT_EQ(*d, m);
    Bytes longer = golden;
    longer.push_back(0);
    EXPECT_EQ(decode_camera_frame_ready(longer).error().code, ErrorCode::kWrongLength);
    EXPECT_EQ(decode_camera_frame_ready(Bytes(golden.begin(), golden.end() - 1)).error().code,
              ErrorCode::kWrongLength);
}

TEST(SimCameraWire, InfoMatchesTheDocumentedBytes) {
    CameraInfo m;
    m.name = "imx296";
    m.max_width_px = 1456;
    m.max_height_px = 1088;
    m.min_width_px = 64;
    m.min_height_px = 64;
    m.width_step_px = 8;
    m.height_step_px = 2;
    m.format_mask = kFormatBitMono8 | kFormatBitRgb888;
    m.min_exposure_us = 30;
    m.max_exposure_us = 1000000;
    m.min_gain_milli = 1000;
    m.max_gain_milli = 16000;
    m.min_frame_duration_us = 16602;
    m.max_frame_duration_us = 1000000;
    m.line_time_ns = 14800;
    m.max_buffers = 16;
    Bytes golden{0x81, 0, 0, 0, 'i', 'm', 'x', '2', '9', '6'};
    golden.resize(36, 0);  // name is 32 bytes, NUL-padded
    for (std::uint32_t w :
         {1456U, 1088U, 64U, 64U, 8U, 2U, 6U, 30U, 1000000U, 1000U, 16000U, 16602U, 1000000U, 14800U, 16U}) {
        golden.push_back(static_cast<std::uint8_t>(w));
        golden.push_back(static_cast<std::uint8_t>(w >> 8));
        golden.push_back(static_cast<std::uint8_t>(w >> 16));
        golden.push_back(static_cast<std::uint8_t>(w >> 24));
    }
    ASSERT_EQ(golden.size(), 96U);
    EXPECT_EQ(golden[36], 0xb0);  // 1456 = 0x05b0, by hand
    EXPECT_EQ(golden[37], 0x05);
    EXPECT_EQ(encoded([&](auto out) { return encode_camera_info(m, out); }), golden);
    auto d = decode_camera_info(golden);
    ASSERT_TRUE(d);
    EXPECT_EQ(*d, m);
    Bytes bad = golden;
    bad[20] = 'x';  // garbage after the name's NUL
    EXPECT_EQ(decode_camera_info(bad).error().code, ErrorCode::kBadMagic);
    bad = golden;
    for (std::size_t i = 4; i < 36; ++i) bad[i] = 'a';  // no NUL at all
    EXPECT_EQ(decode_camera_info(bad).error().code, ErrorCode::kFieldOutOfRange);
}

TEST(SimCameraWire, ConfigReplyCarriesNotes) {
    CameraConfigReply m;
    m.adjusted = true;
    m.config = configure_body();
    m.stride_bytes = 1920;
    m.buffer_size_bytes = 921600;
    m.readout_us = 7104;
    m.notes = "a\nb";
    Bytes golden{0x83, 0x01, 0, 0};
    golden.insert(golden.end(), kConfigureGolden.begin() + 4, kConfigureGolden.end());
    const Bytes tail{0x80, 0x07, 0,    0,  // stride 1920
                     0x00, 0x10, 0x0e, 0,  // 921600 bytes
                     0xc0, 0x1b, 0,    0,  // readout 7104 us
                     0x03, 0x00, 0,    0,  // notes length 3, reserved
                     'a',  '\n', 'b'};
    golden.insert(golden.end(), tail.begin(), tail.end());
    EXPECT_EQ(
        encoded([&](auto out) { return encode_camera_config_reply(CameraMsg::kConfigureReply, m, out); }),
        golden);
    auto d = decode_camera_config_reply(golden);
    ASSERT_TRUE(d) << d.error().message();
    EXPECT_EQ(*d, m);
    Bytes bad = golden;
    bad.pop_back();
    EXPECT_EQ(decode_camera_config_reply(bad).error().code, ErrorCode::kWrongLength);
    bad = golden;
    bad[44] = 0xff;
    bad[45] = 0xff;
    EXPECT_EQ(decode_camera_config_reply(bad).error().code, ErrorCode::kFieldOutOfRange);
}

TEST(SimCameraWire, AckExposureReplyAndErrorMatchTheDocumentedBytes) {
    const Bytes ack{0x84, 0, 0, 0, 0x04, 0, 0, 0};
    EXPECT_EQ(encoded([](auto out) { return encode_camera_ack({CameraMsg::kStart}, out); }), ack);
    EXPECT_EQ(decode_camera_ack(ack)->request, CameraMsg::kStart);
    EXPECT_EQ(decode_camera_ack(Bytes{0x84, 0, 0, 0, 0x86, 0, 0, 0}).error().code,
              ErrorCode::kFieldOutOfRange);  // a reply type is no request

    const Bytes exp{0x85, 0, 0, 0, 0x10, 0x27, 0, 0, 0xe8, 0x03, 0, 0};
    EXPECT_EQ(encoded([](auto out) { return encode_camera_exposure_reply({10000, 1000}, out); }), exp);
    EXPECT_EQ(*decode_camera_exposure_reply(exp), (CameraExposureReply{10000, 1000}));

    const Bytes err{0x8f, 0, 0, 0, 0x04, 0x02, 0x02, 0x00, 'n', 'o'};
    EXPECT_EQ(encoded([](auto out) {
                  return encode_camera_error({0x04, CameraErrorCode::kBadState, "no"}, out);
              }),
              err);
    auto d = decode_camera_error(err);
    ASSERT_TRUE(d);
    EXPECT_EQ(*d, (CameraError{0x04, CameraErrorCode::kBadState, "no"}));
    Bytes bad = err;
    bad[5] = 9;
    EXPECT_STREQ(decode_camera_error(bad).error().field, "CameraError.code");
    bad = err;
    bad[6] = 3;  // says 3 bytes of text, has 2
    EXPECT_EQ(decode_camera_error(bad).error().code, ErrorCode::kWrongLength);
}

TEST(SimCameraWire, EncodersRefuseTooSmallBuffers) {
    std::array<std::uint8_t, 39> small{};
    EXPECT_EQ(encode_camera_frame_ready({}, small), 0U);
    std::array<std::uint8_t, 3> tiny{};
    EXPECT_EQ(encode_camera_simple(CameraMsg::kStart, tiny), 0U);
}

}  // namespace
}  // namespace emask::protocol::sim
