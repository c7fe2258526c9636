// The SocketCAN backend. This kernel has no CAN, so the backend is checked
// by its pure parts and its error paths; it runs for real on vcan in the
// QEMU kernel tests (later issue).
#include <net/if.h>

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "emask/drivers/device_url.hpp"
#include "emask/drivers/socketcan.hpp"

namespace emask::drivers {
namespace {

// What the kernel's raw filter does (can.rst): pass when
// (frame id & mask) == (filter id & mask).
bool kernel_match(const RawCanFilter& f, std::uint32_t frame_id) {
    return (frame_id & f.can_mask) == (f.can_id & f.can_mask);
}

TEST(SocketCanTest, ExactFiltersMaskEffAndRtr) {
    const std::array<std::uint32_t, 3> ids{0x080, 0x081, 0x12345678 | kCanEffFlag};
    auto filters = exact_id_filters(ids);
    ASSERT_TRUE(filters.has_value());
    ASSERT_EQ(filters->size(), 3U);
    EXPECT_EQ((*filters)[0].can_id, 0x080U);
    EXPECT_EQ((*filters)[0].can_mask, 0xC00007FFU);  // CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_SFF_MASK
    EXPECT_EQ((*filters)[2].can_mask, 0xDFFFFFFFU);  // CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_EFF_MASK
    const RawCanFilter& sync = (*filters)[0];
    EXPECT_TRUE(kernel_match(sync, 0x080));
    EXPECT_FALSE(kernel_match(sync, 0x081));                // EMCY of node 1
    EXPECT_FALSE(kernel_match(sync, 0x080 | kCanEffFlag));  // 29-bit frame with the same low bits
    EXPECT_FALSE(kernel_match(sync, 0x080 | kCanRtrFlag));  // remote frame
    EXPECT_TRUE(kernel_match((*filters)[2], 0x12345678 | kCanEffFlag));
    EXPECT_FALSE(kernel_match((*filters)[2], 0x678));
}

TEST(SocketCanTest, FilterIdsOutOfRangeAreRejected) {
    for (std::uint32_t bad : {0x800U, 0x080U | kCanRtrFlag, 0x080U | kCanErrFlag}) {
        auto f = exact_id_filters(std::span<const std::uint32_t>(&bad, 1));
        EXPECT_FALSE(f.has_value()) << std::hex << bad;
        if (!f) {
            EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument);
        }
    }
    EXPECT_TRUE(exact_id_filters({}).has_value());
}

TEST(SocketCanTest, RealtimeStampsBecomeMonotonic) {
    // A frame stamped 2.5 ms before the read keeps that age on the monotonic clock.
    const std::int64_t now_rt = 1'700'000'000'000'000'000;
    const std::int64_t now_mono = 123'456'789'000;
    EXPECT_EQ(realtime_to_monotonic_us(now_rt - 2'500'000, now_rt, now_mono), 123'454'289U);
    EXPECT_EQ(realtime_to_monotonic_us(now_rt, now_rt, now_mono), 123'456'789U);
    // Realtime stepped back after the stamp: never later than now.
    EXPECT_EQ(realtime_to_monotonic_us(now_rt + 5'000'000'000, now_rt, now_mono), 123'456'789U);
    // Never below zero.
    EXPECT_EQ(realtime_to_monotonic_us(0, now_rt, now_mono), 0U);
}

TEST(SocketCanTest, BackoffIsBoundedAndDoubles) {
    TxRetryPolicy p;
    p.max_retries = 6;
    p.first_backoff_us = 100;
    p.max_backoff_us = 1000;
    EXPECT_EQ(tx_backoff_us(p, 0), 100U);
    EXPECT_EQ(tx_backoff_us(p, 1), 200U);
    EXPECT_EQ(tx_backoff_us(p, 3), 800U);
    EXPECT_EQ(tx_backoff_us(p, 4), 1000U);
    EXPECT_EQ(tx_backoff_us(p, 40), 1000U);
    EXPECT_EQ(tx_backoff_budget_us(p), 100U + 200 + 400 + 800 + 1000 + 1000);
    const TxRetryPolicy defaults;
    EXPECT_GT(tx_backoff_budget_us(defaults), 1000U);
    EXPECT_LT(tx_backoff_budget_us(defaults), 20'000U);  // a send never blocks the loop for long
}

TEST(SocketCanTest, AbsentInterfaceIsNotFoundAndNamesItAndTheKey) {
    if (::if_nametoindex("can0") != 0) GTEST_SKIP() << "this machine has a can0";
    auto bus = open_can_bus("socketcan:can0", "bus.can");
    ASSERT_FALSE(bus.has_value());
    EXPECT_EQ(bus.status().code(), StatusCode::kNotFound);
    EXPECT_EQ(
        bus.status().message(),
        "no such CAN interface can0 (bus.can = socketcan:can0; is the interface up? see boards/README.md)");
}

TEST(SocketCanTest, BadUrls) {
    for (const char* url : {"socketcan:", "socketcan:can0:extra", "socketcan:averyveryverylongname0"}) {
        auto bus = open_can_bus(url, "bus.can");
        ASSERT_FALSE(bus.has_value()) << url;
        EXPECT_EQ(bus.status().code(), StatusCode::kInvalidArgument) << url;
        EXPECT_NE(bus.status().message().find("bus.can"), std::string::npos) << bus.status().message();
    }
}

TEST(SocketCanTest, NonCanInterfaceIsRefused) {
    // "lo" always exists; it is not CAN (or this kernel has no CAN at all).
    auto bus = open_can_bus("socketcan:lo", "bus.can");
    ASSERT_FALSE(bus.has_value());
    EXPECT_EQ(bus.status().code(), StatusCode::kUnsupported);
    EXPECT_NE(bus.status().message().find("socketcan:lo"), std::string::npos) << bus.status().message();
}

}  // namespace
}  // namespace emask::drivers
