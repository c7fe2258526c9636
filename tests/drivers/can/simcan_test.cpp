// The simcan backend against a scripted hub: the test plays the simulator's
// side of the socket byte by byte (docs/sim/can.md), so each CanBus rule
// (timestamps, own echoes, filters, drops, malformed input, disconnects) is
// checked in isolation. The real hub is tested in tests/sim/test/can/.
#include <gtest/gtest.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/sim/can_wire.hpp"
#include "emask/protocol/sim/hello.hpp"

namespace emask::drivers {
namespace {

namespace ps = emask::protocol::sim;

// A listening SOCK_SEQPACKET socket that answers one Hello with `status`.
class ScriptedHub {
public:
    explicit ScriptedHub(const std::string& path) : path_(path) {
        listen_fd_.reset(::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0));
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::memcpy(addr.sun_path, path.c_str(), path.size());
        EXPECT_EQ(::bind(listen_fd_.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
        EXPECT_EQ(::listen(listen_fd_.get(), 4), 0);
    }

    // Opens the backend while this thread-less hub answers the handshake.
    Expected<std::unique_ptr<CanBus>> open(ps::WelcomeStatus status = ps::WelcomeStatus::kOk,
                                           ps::SimService service = ps::SimService::kCan) {
        std::thread server([&] {
            pollfd p{listen_fd_.get(), POLLIN, 0};
            if (::poll(&p, 1, 2000) != 1) return;
            peer_.reset(::accept4(listen_fd_.get(), nullptr, nullptr, SOCK_CLOEXEC));
            std::array<std::uint8_t, 64> buf{};
            const ssize_t n = ::recv(peer_.get(), buf.data(), buf.size(), 0);
            if (n > 0) hello_ = ps::decode_hello(std::span<const std::uint8_t>(buf.data(), n)).ok();
            const std::string w = ps::encode_welcome(ps::Welcome{
                ps::kSimProtocolVersion, service, status, status == ps::WelcomeStatus::kOk ? "" : "go away"});
            (void)::send(peer_.get(), w.data(), w.size(), MSG_NOSIGNAL);
        });
        auto bus = open_can_bus("simcan:" + path_, "bus.can");
        server.join();
        return bus;
    }

    void send_bytes(std::span<const std::uint8_t> bytes) {
        ASSERT_EQ(::send(peer_.get(), bytes.data(), bytes.size(), MSG_NOSIGNAL),
                  static_cast<ssize_t>(bytes.size()));
    }
    void send_record(const ps::CanRecord& r) { send_bytes(ps::encode_can_record(r)); }

    // The next record the backend sent, or an empty vector after 1 s.
    std::vector<std::uint8_t> next_bytes() {
        pollfd p{peer_.get(), POLLIN, 0};
        if (::poll(&p, 1, 1000) != 1) return {};
        std::vector<std::uint8_t> buf(64);
        const ssize_t n = ::recv(peer_.get(), buf.data(), buf.size(), MSG_DONTWAIT);
        buf.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
        return buf;
    }

    void hang_up() { peer_.reset(); }
    bool got_hello() const { return hello_; }

private:
    std::string path_;
    UniqueFd listen_fd_;
    UniqueFd peer_;
    bool hello_ = false;
};

ps::CanRecord record(std::uint32_t id, std::uint64_t t_us, std::uint32_t flags = 0,
                     std::uint32_t dropped = 0) {
    ps::CanRecord r;
    r.frame.can_id = id;
    r.frame.len = 1;
    r.frame.data[0] = 0x5A;
    r.timestamp_us = t_us;
    r.flags = flags;
    r.rx_dropped = dropped;
    return r;
}

class SimCanTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string tmpl = (std::filesystem::temp_directory_path() / "emask-simcan-XXXXXX").string();
        ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
        dir_ = tmpl;
        hub_ = std::make_unique<ScriptedHub>(dir_ + "/can.sock");
    }
    void TearDown() override {
        hub_.reset();
        std::filesystem::remove_all(dir_);
    }
    std::unique_ptr<CanBus> open() {
        auto bus = hub_->open();
        EXPECT_TRUE(bus.has_value()) << bus.status().message();
        EXPECT_TRUE(hub_->got_hello());
        return bus.has_value() ? std::move(*bus) : nullptr;
    }

    std::string dir_;
    std::unique_ptr<ScriptedHub> hub_;
};

TEST_F(SimCanTest, SendsTheDocumentedRecord) {
    auto bus = open();
    ASSERT_TRUE(bus);
    EXPECT_EQ(bus->url(), "simcan:" + dir_ + "/can.sock");
    auto f = make_can_frame(0x601, std::array<std::uint8_t, 3>{0x40, 0x41, 0x60});
    ASSERT_TRUE(f.has_value());
    ASSERT_TRUE(bus->send(*f));
    const std::vector<std::uint8_t> expected{0x01, 0x06, 0, 0, 3, 0, 0, 0, 0x40, 0x41, 0x60, 0, 0, 0, 0, 0,
                                             0,    0,    0, 0, 0, 0, 0, 0, 0,    0,    0,    0, 0, 0, 0, 0};
    EXPECT_EQ(hub_->next_bytes(), expected);
    EXPECT_EQ(bus->stats().frames_sent, 1u);

    CanFrame bad{};
    bad.can_id = 0x123;
    bad.len = 9;
    const Status s = bus->send(bad);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("simcan:"), std::string::npos) << s.message();
    EXPECT_TRUE(hub_->next_bytes().empty());  // nothing reached the bus
    EXPECT_EQ(bus->stats().frames_sent, 1u);
}

TEST_F(SimCanTest, DeliversTheHubsTimestampAndPollsReadable) {
    auto bus = open();
    ASSERT_TRUE(bus);
    ASSERT_GE(bus->fd(), 0);
    pollfd p{bus->fd(), POLLIN, 0};
    EXPECT_EQ(::poll(&p, 1, 0), 0);
    EXPECT_EQ(bus->receive(0).status().code(), StatusCode::kTimeout);

    hub_->send_record(record(0x181, 123'456'789));
    EXPECT_EQ(::poll(&p, 1, 1000), 1);
    auto rx = bus->receive(0);
    ASSERT_TRUE(rx.has_value()) << rx.status().message();
    EXPECT_EQ(rx->frame.can_id, 0x181u);
    EXPECT_EQ(rx->frame.len, 1);
    EXPECT_EQ(rx->frame.data[0], 0x5A);
    EXPECT_EQ(rx->timestamp_us, 123'456'789u);
    EXPECT_FALSE(rx->own);
    EXPECT_FALSE(rx->is_error());
    EXPECT_EQ(bus->stats().frames_received, 1u);
    EXPECT_EQ(bus->state(), CanBusState::kErrorActive);
}

TEST_F(SimCanTest, ReceiveWaitsAtMostItsTimeout) {
    auto bus = open();
    ASSERT_TRUE(bus);
    const MonotonicUs t0 = monotonic_now_us();
    EXPECT_EQ(bus->receive(30'000).status().code(), StatusCode::kTimeout);
    const MonotonicUs waited = monotonic_now_us() - t0;
    EXPECT_GE(waited, 30'000u);
    EXPECT_LE(waited, 30'000u + 50'000u);
}

TEST_F(SimCanTest, OwnEchoesOnlyWhenAskedFor) {
    auto bus = open();
    ASSERT_TRUE(bus);
    hub_->send_record(record(0x080, 10, ps::can_record_flag::kOwn));
    hub_->send_record(record(0x181, 20));
    auto rx = bus->receive(1'000'000);
    ASSERT_TRUE(rx.has_value()) << rx.status().message();
    EXPECT_EQ(rx->frame.can_id, 0x181u);  // the echo was skipped

    ASSERT_TRUE(bus->set_receive_own(true));
    hub_->send_record(record(0x080, 30, ps::can_record_flag::kOwn));
    rx = bus->receive(1'000'000);
    ASSERT_TRUE(rx.has_value()) << rx.status().message();
    EXPECT_EQ(rx->frame.can_id, 0x080u);
    EXPECT_TRUE(rx->own);
    EXPECT_EQ(rx->timestamp_us, 30u);
    EXPECT_EQ(bus->stats().frames_received, 2u);
}

TEST_F(SimCanTest, ExactIdFiltersIncludeTheEffAndRtrFlags) {
    auto bus = open();
    ASSERT_TRUE(bus);
    const std::array<std::uint32_t, 2> ids{0x080, kCanEffFlag | 0x181};
    ASSERT_TRUE(bus->set_filters(ids));
    hub_->send_record(record(0x081, 1));                // another node's EMCY
    hub_->send_record(record(kCanEffFlag | 0x080, 2));  // extended 0x080: not SYNC
    hub_->send_record(record(kCanRtrFlag | 0x080, 3));  // remote 0x080
    hub_->send_record(record(0x181, 4));                // 11-bit 0x181: not the 29-bit one
    hub_->send_record(record(0x080, 5));
    hub_->send_record(record(kCanEffFlag | 0x181, 6));
    auto a = bus->receive(1'000'000);
    auto b = bus->receive(1'000'000);
    ASSERT_TRUE(a.has_value() && b.has_value());
    EXPECT_EQ(a->timestamp_us, 5u);
    EXPECT_EQ(b->timestamp_us, 6u);
    EXPECT_EQ(bus->receive(20'000).status().code(), StatusCode::kTimeout);

    ASSERT_TRUE(bus->set_filters({}));  // empty: everything passes again
    hub_->send_record(record(0x7FF, 7));
    auto c = bus->receive(1'000'000);
    ASSERT_TRUE(c.has_value());
    EXPECT_EQ(c->timestamp_us, 7u);

    const std::array<std::uint32_t, 1> bad{0x800};
    EXPECT_EQ(bus->set_filters(bad).code(), StatusCode::kInvalidArgument);
}

TEST_F(SimCanTest, RxDroppedFollowsTheHubsCount) {
    auto bus = open();
    ASSERT_TRUE(bus);
    hub_->send_record(record(0x181, 1, 0, 7));
    ASSERT_TRUE(bus->receive(1'000'000).has_value());
    EXPECT_EQ(bus->stats().rx_dropped, 7u);
    // A filtered-out record still carries the count.
    const std::array<std::uint32_t, 1> ids{0x080};
    ASSERT_TRUE(bus->set_filters(ids));
    hub_->send_record(record(0x181, 2, 0, 9));
    EXPECT_EQ(bus->receive(50'000).status().code(), StatusCode::kTimeout);
    EXPECT_EQ(bus->stats().rx_dropped, 9u);
}

TEST_F(SimCanTest, MalformedRecordsAreProtocolErrorsNamingTheField) {
    auto bus = open();
    ASSERT_TRUE(bus);
    auto bytes = ps::encode_can_record(record(0x181, 1));
    bytes[4] = 9;
    hub_->send_bytes(bytes);
    auto rx = bus->receive(1'000'000);
    ASSERT_FALSE(rx.has_value());
    EXPECT_EQ(rx.status().code(), StatusCode::kProtocol);
    EXPECT_NE(rx.status().message().find("CanRecord.frame.len"), std::string::npos) << rx.status().message();

    hub_->send_bytes(std::span<const std::uint8_t>(bytes.data(), 16));  // a bare struct can_frame
    rx = bus->receive(1'000'000);
    ASSERT_FALSE(rx.has_value());
    EXPECT_EQ(rx.status().code(), StatusCode::kProtocol);
    EXPECT_NE(rx.status().message().find("wrong-length"), std::string::npos) << rx.status().message();

    const std::vector<std::uint8_t> huge(200, 0);
    hub_->send_bytes(huge);
    rx = bus->receive(1'000'000);
    ASSERT_FALSE(rx.has_value());
    EXPECT_EQ(rx.status().code(), StatusCode::kProtocol);

    // The connection survives: the next good record is delivered.
    hub_->send_record(record(0x181, 42));
    rx = bus->receive(1'000'000);
    ASSERT_TRUE(rx.has_value()) << rx.status().message();
    EXPECT_EQ(rx->timestamp_us, 42u);
}

TEST_F(SimCanTest, HubHangingUpIsDisconnected) {
    auto bus = open();
    ASSERT_TRUE(bus);
    hub_->send_record(record(0x181, 1));
    hub_->hang_up();
    // What was sent before the hang-up is still delivered, then the end.
    ASSERT_TRUE(bus->receive(1'000'000).has_value());
    auto rx = bus->receive(1'000'000);
    ASSERT_FALSE(rx.has_value());
    EXPECT_EQ(rx.status().code(), StatusCode::kDisconnected);
    EXPECT_NE(rx.status().message().find("bus.can"), std::string::npos) << rx.status().message();
    EXPECT_NE(rx.status().message().find("emask-sim"), std::string::npos);
    auto f = make_can_frame(0x123, {});
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(bus->send(*f).code(), StatusCode::kDisconnected);
}

TEST_F(SimCanTest, FullSocketBufferIsRetriedThenBusy) {
    auto bus = open();
    ASSERT_TRUE(bus);
    const int small = 4096;
    ASSERT_EQ(::setsockopt(bus->fd(), SOL_SOCKET, SO_SNDBUF, &small, sizeof small), 0);
    auto f = make_can_frame(0x181, std::array<std::uint8_t, 8>{});
    ASSERT_TRUE(f.has_value());
    Status s;
    int sent = 0;
    for (; sent < 10'000 && (s = bus->send(*f)); ++sent) {
    }
    EXPECT_GT(sent, 0);
    EXPECT_LT(sent, 10'000);  // the hub never reads: the buffer must fill
    EXPECT_EQ(s.code(), StatusCode::kBusy);
    EXPECT_NE(s.message().find("socket buffer full"), std::string::npos) << s.message();
    EXPECT_EQ(bus->stats().tx_failed, 1u);
    EXPECT_EQ(bus->stats().tx_retries, 8u);  // TxRetryPolicy default
    EXPECT_EQ(bus->stats().frames_sent, static_cast<std::uint64_t>(sent));
}

TEST_F(SimCanTest, RefusedOrWrongSocketsAreExplained) {
    auto refused = hub_->open(ps::WelcomeStatus::kRefused);
    ASSERT_FALSE(refused.has_value());
    EXPECT_EQ(refused.status().code(), StatusCode::kProtocol);
    EXPECT_NE(refused.status().message().find("go away"), std::string::npos) << refused.status().message();
    EXPECT_NE(refused.status().message().find("bus.can"), std::string::npos);

    auto wrong = hub_->open(ps::WelcomeStatus::kWrongService, ps::SimService::kGpio);
    ASSERT_FALSE(wrong.has_value());
    EXPECT_EQ(wrong.status().code(), StatusCode::kProtocol);
    EXPECT_NE(wrong.status().message().find("simgpio"), std::string::npos) << wrong.status().message();
}

TEST(SimCanUrl, BadUrlsAndMissingSimulator) {
    auto none = open_can_bus("simcan:/nonexistent/emask/can.sock", "bus.can");
    ASSERT_FALSE(none.has_value());
    EXPECT_EQ(none.status().code(), StatusCode::kNotFound);
    EXPECT_NE(none.status().message().find("simcan:/nonexistent/emask/can.sock (bus.can)"), std::string::npos)
        << none.status().message();

    auto two_fields = open_can_bus("simcan:/tmp/a:b", "bus.can");
    ASSERT_FALSE(two_fields.has_value());
    EXPECT_EQ(two_fields.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(two_fields.status().message().find("expected simcan:PATH"), std::string::npos);

    auto too_long = open_can_bus("simcan:/" + std::string(200, 'x'), "bus.can");
    ASSERT_FALSE(too_long.has_value());
    EXPECT_EQ(too_long.status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace emask::drivers
