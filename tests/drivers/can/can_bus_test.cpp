// CanBus pieces that need no kernel: error-frame decoding and the bus state,
// frame text (cansend / candump syntax), frame validation, the memory bus.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "emask/drivers/can_bus.hpp"
#include "emask/drivers/can_bus_memory.hpp"
#include "emask/drivers/can_error.hpp"
#include "emask/drivers/can_frame_text.hpp"

namespace emask::drivers {
namespace {

// ---------------------------------------------------------- error frames ---
// Vectors written from include/uapi/linux/can/error.h: can_id = CAN_ERR_FLAG
// (0x20000000) | class, data[1] controller detail, data[6]/[7] counters.

TEST(CanErrorTest, NotAnErrorFrame) {
    const std::array<std::uint8_t, 8> d{};
    EXPECT_FALSE(decode_can_error(0x080, d).has_value());
}

TEST(CanErrorTest, BusOff) {
    const std::array<std::uint8_t, 8> d{};
    const auto e = decode_can_error(0x20000040, d);
    ASSERT_TRUE(e.has_value());
    EXPECT_TRUE(e->bus_off());
    EXPECT_FALSE(e->no_ack());
    EXPECT_EQ(next_can_bus_state(CanBusState::kErrorActive, *e), CanBusState::kBusOff);
    EXPECT_EQ(describe(*e), "bus-off");
}

TEST(CanErrorTest, ControllerPassiveAndWarning) {
    const std::array<std::uint8_t, 8> tx_passive{0x00, 0x20, 0, 0, 0, 0, 0x80, 0x00};
    const auto p = decode_can_error(0x20000204, tx_passive);
    ASSERT_TRUE(p.has_value());
    EXPECT_TRUE(p->error_passive());
    EXPECT_FALSE(p->error_warning());
    EXPECT_TRUE(p->has(can_err::kCounters));
    EXPECT_EQ(p->tx_error_count, 0x80);
    EXPECT_EQ(next_can_bus_state(CanBusState::kErrorActive, *p), CanBusState::kErrorPassive);
    EXPECT_EQ(describe(*p), "controller: tx-passive, tx-error-count=128 rx-error-count=0");

    const std::array<std::uint8_t, 8> rx_warning{0x00, 0x04, 0, 0, 0, 0, 0, 0};
    const auto w = decode_can_error(0x20000004, rx_warning);
    ASSERT_TRUE(w.has_value());
    EXPECT_TRUE(w->error_warning());
    EXPECT_EQ(next_can_bus_state(CanBusState::kErrorActive, *w), CanBusState::kErrorWarning);
    // Falling back from passive to warning is reported the same way.
    EXPECT_EQ(next_can_bus_state(CanBusState::kErrorPassive, *w), CanBusState::kErrorWarning);

    const std::array<std::uint8_t, 8> active{0x00, 0x40, 0, 0, 0, 0, 0, 0};
    const auto a = decode_can_error(0x20000004, active);
    ASSERT_TRUE(a.has_value());
    EXPECT_EQ(next_can_bus_state(CanBusState::kErrorPassive, *a), CanBusState::kErrorActive);
}

TEST(CanErrorTest, AckTxTimeoutAndRestart) {
    const std::array<std::uint8_t, 8> d{};
    const auto ack = decode_can_error(0x20000020, d);
    ASSERT_TRUE(ack.has_value());
    EXPECT_TRUE(ack->no_ack());
    EXPECT_EQ(next_can_bus_state(CanBusState::kErrorActive, *ack), CanBusState::kErrorActive);
    const auto tx = decode_can_error(0x20000001, d);
    ASSERT_TRUE(tx.has_value());
    EXPECT_TRUE(tx->tx_timeout());
    EXPECT_EQ(describe(*tx), "tx-timeout");
    // Only a restart leaves bus-off; a warning meanwhile does not.
    const std::array<std::uint8_t, 8> warn{0x00, 0x08, 0, 0, 0, 0, 0, 0};
    EXPECT_EQ(next_can_bus_state(CanBusState::kBusOff, *decode_can_error(0x20000004, warn)),
              CanBusState::kBusOff);
    const auto restarted = decode_can_error(0x20000100, d);
    ASSERT_TRUE(restarted.has_value());
    EXPECT_TRUE(restarted->restarted());
    EXPECT_EQ(next_can_bus_state(CanBusState::kBusOff, *restarted), CanBusState::kErrorActive);
}

TEST(CanErrorTest, ShortErrorFrameReadsMissingBytesAsZero) {
    const std::array<std::uint8_t, 2> d{0x00, 0x10};
    const auto e = decode_can_error(0x20000004, d);
    ASSERT_TRUE(e.has_value());
    EXPECT_TRUE(e->error_passive());
    EXPECT_EQ(e->tx_error_count, 0);
}

TEST(CanErrorTest, EncodeMatchesTheKernelLayout) {
    CanError e;
    e.classes = can_err::kController | can_err::kCounters;
    e.controller = can_err::kCtrlRxPassive;
    e.tx_error_count = 3;
    e.rx_error_count = 130;
    std::array<std::uint8_t, 8> d{};
    EXPECT_EQ(encode_can_error(e, d), 0x20000204U);
    const std::array<std::uint8_t, 8> expected{0x00, 0x10, 0, 0, 0, 0, 3, 130};
    EXPECT_EQ(d, expected);
}

// ------------------------------------------------------------ frame text ---

TEST(CanFrameTextTest, ParsesCansendSyntax) {
    auto f = parse_can_frame_text("123#DEADBEEF");
    ASSERT_TRUE(f.has_value()) << f.status().message();
    EXPECT_EQ(f->can_id, 0x123U);
    ASSERT_EQ(f->len, 4);
    EXPECT_EQ(f->data[0], 0xDE);
    EXPECT_EQ(f->data[3], 0xEF);

    f = parse_can_frame_text("1F334455#11.22");
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(f->can_id, 0x1F334455U | kCanEffFlag);
    EXPECT_EQ(f->len, 2);

    f = parse_can_frame_text("080#");
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(f->can_id, 0x080U);
    EXPECT_EQ(f->len, 0);

    f = parse_can_frame_text("701#R");
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(f->can_id, 0x701U | kCanRtrFlag);
    f = parse_can_frame_text("701#R1");
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(f->len, 1);
}

TEST(CanFrameTextTest, RejectsWhatCansendRejects) {
    for (const char* bad : {"123", "12#00", "1234#00", "800#00", "G23#00", "123#0", "123#001122334455667788",
                            "123##1", "123#R9", "123#zz", "2FFFFFFF#00"}) {
        auto f = parse_can_frame_text(bad);
        EXPECT_FALSE(f.has_value()) << bad;
        if (!f) {
            EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument) << bad;
            EXPECT_NE(f.status().message().find(bad), std::string::npos) << f.status().message();
        }
    }
}

TEST(CanFrameTextTest, FormatsLikeCandumpLog) {
    CanFrame f{};
    f.can_id = 0x181;
    f.len = 3;
    f.data = {0x37, 0x06, 0xFF};
    EXPECT_EQ(format_can_frame_text(f), "181#3706FF");
    f.can_id = 0x12345678 | kCanEffFlag;
    f.len = 0;
    EXPECT_EQ(format_can_frame_text(f), "12345678#");
    CanRx rx;
    rx.frame.can_id = 0x080;
    rx.timestamp_us = 12'000'345;
    rx.own = true;
    EXPECT_EQ(format_can_log_line(rx, "can0"), "(12.000345) can0 080#  (own)");
    CanRx err;
    err.frame.can_id = 0x20000040;
    err.frame.len = 8;
    err.error = decode_can_error(err.frame.can_id, err.frame.data);
    err.timestamp_us = 1'000'000;
    EXPECT_EQ(format_can_log_line(err, "can0"), "(1.000000) can0 00000040#0000000000000000  ERROR: bus-off");
}

TEST(CanFrameTest, ValidatesIdsAndLength) {
    const std::array<std::uint8_t, 2> two{1, 2};
    EXPECT_TRUE(make_can_frame(0x7FF, two).has_value());
    EXPECT_FALSE(make_can_frame(0x800, two).has_value());
    EXPECT_TRUE(make_can_frame(0x1FFFFFFF | kCanEffFlag, two).has_value());
    const std::array<std::uint8_t, 9> nine{};
    EXPECT_FALSE(make_can_frame(0x100, nine).has_value());
    CanFrame err{};
    err.can_id = kCanErrFlag | 0x40;
    EXPECT_EQ(validate_can_frame(err).code(), StatusCode::kInvalidArgument);
    CanFrame long_frame{};
    long_frame.len = 9;
    EXPECT_EQ(validate_can_frame(long_frame).code(), StatusCode::kInvalidArgument);
}

TEST(CanBusTest, UnknownSchemeAndSimcanAreExplained) {
    auto bus = open_can_bus("bogus:can0", "bus.can");
    ASSERT_FALSE(bus.has_value());
    EXPECT_EQ(bus.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(bus.status().message().find("bus.can"), std::string::npos);
    // simcan with no simulator listening (simcan_test.cpp covers the rest).
    bus = open_can_bus("simcan:/run/emask/can.sock", "bus.can");
    ASSERT_FALSE(bus.has_value());
    EXPECT_EQ(bus.status().code(), StatusCode::kNotFound);
    EXPECT_NE(bus.status().message().find("is emask-sim running?"), std::string::npos);
    EXPECT_NE(bus.status().message().find("bus.can"), std::string::npos);
    bus = open_can_bus("can0", "bus.can");
    ASSERT_FALSE(bus.has_value());
    EXPECT_EQ(bus.status().code(), StatusCode::kInvalidArgument);
}

// ------------------------------------------------------------ memory bus ---

CanFrame frame(std::uint32_t id, std::uint8_t len = 0) {
    CanFrame f{};
    f.can_id = id;
    f.len = len;
    return f;
}

TEST(MemoryCanBusTest, NodesSeeEachOtherButNotThemselves) {
    MemoryCanNetwork net(5'000'000);
    auto a = net.attach("a");
    auto b = net.attach("b");
    auto c = net.attach("c");
    ASSERT_TRUE(a->send(frame(0x123, 2)));
    for (auto* n : {b.get(), c.get()}) {
        auto rx = n->receive(0);
        ASSERT_TRUE(rx.has_value());
        EXPECT_EQ(rx->frame.can_id, 0x123U);
        EXPECT_EQ(rx->timestamp_us, 5'000'000U);
        EXPECT_FALSE(rx->own);
    }
    EXPECT_EQ(a->receive(0).status().code(), StatusCode::kTimeout);
    ASSERT_EQ(net.log().size(), 1U);
    EXPECT_EQ(net.log()[0].sender, "a");
    EXPECT_EQ(a->stats().frames_sent, 1U);
    EXPECT_EQ(b->stats().frames_received, 1U);
}

TEST(MemoryCanBusTest, ExactFiltersKeepSyncAndEmcyApart) {
    MemoryCanNetwork net;
    auto a = net.attach("a");
    auto b = net.attach("b");
    const std::uint32_t sync_only = 0x080;
    ASSERT_TRUE(b->set_filters(std::span<const std::uint32_t>(&sync_only, 1)));
    ASSERT_TRUE(a->send(frame(0x081, 8)));             // EMCY of node 1
    ASSERT_TRUE(a->send(frame(0x080 | kCanEffFlag)));  // an extended frame with the same low bits
    ASSERT_TRUE(a->send(frame(0x080 | kCanRtrFlag)));  // a remote frame
    ASSERT_TRUE(a->send(frame(0x080)));                // SYNC
    auto rx = b->receive(0);
    ASSERT_TRUE(rx.has_value());
    EXPECT_EQ(rx->frame.can_id, 0x080U);
    EXPECT_EQ(b->receive(0).status().code(), StatusCode::kTimeout);
    const std::uint32_t bad = 0x800;
    EXPECT_EQ(b->set_filters(std::span<const std::uint32_t>(&bad, 1)).code(), StatusCode::kInvalidArgument);
}

TEST(MemoryCanBusTest, OwnFramesLatencyAndClock) {
    MemoryCanNetwork net(1'000'000);
    net.set_latency_us(150);
    auto a = net.attach("a");
    auto b = net.attach("b");
    ASSERT_TRUE(a->set_receive_own(true));
    ASSERT_TRUE(a->send(frame(0x080)));
    // In flight: not receivable before its stamp.
    EXPECT_EQ(b->receive(0).status().code(), StatusCode::kTimeout);
    net.advance_us(149);
    EXPECT_EQ(b->receive(0).status().code(), StatusCode::kTimeout);
    net.advance_us(1);
    auto rx = b->receive(0);
    ASSERT_TRUE(rx.has_value());
    EXPECT_EQ(rx->timestamp_us, 1'000'150U);
    auto own = a->receive(0);
    ASSERT_TRUE(own.has_value());
    EXPECT_TRUE(own->own);
    EXPECT_EQ(own->timestamp_us, 1'000'150U);
    net.set_now_us(10);  // the clock never runs backwards
    EXPECT_EQ(net.now_us(), 1'000'150U);
    EXPECT_EQ(a->now_us(), net.now_us());
}

TEST(MemoryCanBusTest, ErrorsBusOffAndFullQueue) {
    MemoryCanNetwork net;
    auto a = net.attach("a");
    auto b = net.attach("b", /*rx_capacity=*/2);
    CanError passive;
    passive.classes = can_err::kController;
    passive.controller = can_err::kCtrlTxPassive;
    net.inject_error(passive);
    auto rx = a->receive(0);
    ASSERT_TRUE(rx.has_value());
    ASSERT_TRUE(rx->is_error());
    EXPECT_TRUE(rx->error->error_passive());
    EXPECT_EQ(rx->frame.can_id, 0x20000004U);
    EXPECT_EQ(a->state(), CanBusState::kErrorPassive);

    a->force_bus_off(true);
    rx = a->receive(0);
    ASSERT_TRUE(rx.has_value());
    EXPECT_TRUE(rx->error->bus_off());
    EXPECT_EQ(a->state(), CanBusState::kBusOff);
    EXPECT_EQ(a->send(frame(0x100)).code(), StatusCode::kDisconnected);
    a->force_bus_off(false);
    ASSERT_TRUE(a->receive(0).has_value());
    EXPECT_EQ(a->state(), CanBusState::kErrorActive);

    a->fail_next_sends(1);
    EXPECT_EQ(a->send(frame(0x100)).code(), StatusCode::kBusy);
    EXPECT_TRUE(a->send(frame(0x100)));
    EXPECT_EQ(a->stats().tx_failed, 2U);

    // b holds 2 (the passive report and 0x100): 0x101 and 0x102 are dropped and counted.
    ASSERT_TRUE(a->send(frame(0x101)));
    ASSERT_TRUE(a->send(frame(0x102)));
    EXPECT_EQ(b->queued(), 2U);
    EXPECT_EQ(b->stats().rx_dropped, 2U);
}

}  // namespace
}  // namespace emask::drivers
