// The virtual camera against a hand-driven client: bad requests and a
// client that dies while it holds every buffer.
#include <thread>

#include "camera_fixture.hpp"
#include "emask/drivers/sim_socket.hpp"
#include "emask/protocol/sim/camera_wire.hpp"

namespace emask::sim::testing {
namespace {

namespace ps = emask::protocol::sim;
using namespace std::chrono_literals;

class RawClient {
public:
    explicit RawClient(const std::string& path) {
        auto fd =
            drivers::connect_sim_socket(path, ps::SimService::kCamera, ps::SimRole::kPeer, "raw client");
        EXPECT_TRUE(fd) << fd.status().message();
        if (fd) fd_ = std::move(*fd);
    }
    void send(std::span<const std::uint8_t> rec) {
        EXPECT_TRUE(drivers::send_sim_record(fd_.get(), rec, 500).is_ok());
    }
    void send_simple(ps::CameraMsg type) {
        ps::CameraRecord r{};
        send(std::span<const std::uint8_t>(r.data(), ps::encode_camera_simple(type, r)));
    }
    // The next record (descriptors that come with it are closed by the kernel).
    std::vector<std::uint8_t> receive() {
        ps::CameraRecord r{};
        auto n = drivers::receive_sim_record(fd_.get(), r, 1000);
        EXPECT_TRUE(n) << n.status().message();
        return n ? std::vector<std::uint8_t>(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(*n))
                 : std::vector<std::uint8_t>{};
    }
    void close() { fd_.reset(); }

private:
    drivers::UniqueFd fd_;
};

TEST_F(VirtualCameraTest, MalformedAndOutOfOrderRequestsGetAnErrorRecord) {
    ASSERT_NO_FATAL_FAILURE(start_sim());
    RawClient c(options_.socket_path);
    c.send(std::vector<std::uint8_t>{0x42, 0, 0, 0});
    auto e = ps::decode_camera_error(c.receive());
    ASSERT_TRUE(e);
    EXPECT_EQ(e->code, ps::CameraErrorCode::kBadRequest);
    EXPECT_EQ(e->request, 0x42);
    c.send_simple(ps::CameraMsg::kStart);  // before Configure
    e = ps::decode_camera_error(c.receive());
    ASSERT_TRUE(e);
    EXPECT_EQ(e->code, ps::CameraErrorCode::kBadState);
    EXPECT_NE(e->text.find("before configure"), std::string::npos);
    ps::CameraRecord r{};
    c.send(std::span<const std::uint8_t>(r.data(), ps::encode_camera_release(7, r)));
    e = ps::decode_camera_error(c.receive());
    ASSERT_TRUE(e);
    EXPECT_EQ(e->code, ps::CameraErrorCode::kInvalid);
    EXPECT_GE(sim_->stats().protocol_errors, 2U);
    c.send_simple(ps::CameraMsg::kGetInfo);  // still answering
    auto info = ps::decode_camera_info(c.receive());
    ASSERT_TRUE(info);
    EXPECT_EQ(info->name, "imx296");
    EXPECT_EQ(info->max_width_px, 1456U);
    EXPECT_EQ(info->max_gain_milli, 16000U);
}

TEST_F(VirtualCameraTest, AClientThatDiesHoldingEveryBufferGivesThemBack) {
    ASSERT_NO_FATAL_FAILURE(start_sim());
    {
        RawClient c(options_.socket_path);
        ps::CameraConfigBody body;
        body.width_px = 320;
        body.height_px = 240;
        body.frame_duration_us = 10'000;
        body.buffer_count = 4;
        ps::CameraRecord r{};
        c.send(std::span<const std::uint8_t>(
            r.data(), ps::encode_camera_config_request(ps::CameraMsg::kConfigure, body, r)));
        ASSERT_TRUE(ps::decode_camera_config_reply(c.receive()));
        c.send_simple(ps::CameraMsg::kStart);
        ASSERT_TRUE(ps::decode_camera_ack(c.receive()));
        for (int i = 0; i < 4; ++i)
            ASSERT_TRUE(ps::decode_camera_frame_ready(c.receive()));  // never released
        std::this_thread::sleep_for(50ms);
        c.close();
    }
    EXPECT_GE(sim_->stats().dropped_no_buffer, 1U);
    // A new client gets the camera and all its buffers.
    ASSERT_NO_FATAL_FAILURE(open());
    drivers::CameraConfig cfg = small_config();
    ASSERT_TRUE(camera_->validate(cfg));
    ASSERT_TRUE(camera_->configure(cfg).is_ok());
    ASSERT_TRUE(camera_->start().is_ok());
    std::vector<drivers::Frame> held;
    for (int i = 0; i < 4; ++i) {
        held.push_back(next());
        ASSERT_TRUE(held.back());
        EXPECT_EQ(held.back().meta().dropped_before, 0U);
    }
    EXPECT_EQ(sim_->stats().clients, 2U);
}

}  // namespace
}  // namespace emask::sim::testing
