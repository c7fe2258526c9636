// Golden bytes from docs/protocol-sim.md §1, written by hand.
#include "emask/protocol/sim/hello.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace emask::protocol::sim {
namespace {

using Bytes = std::vector<std::uint8_t>;

TEST(SimHello, EncodesTheDocumentedBytes) {
    const auto bytes = encode_hello(Hello{1, SimService::kHid, SimRole::kHost});
    EXPECT_EQ(Bytes(bytes.begin(), bytes.end()), (Bytes{'E', 'M', 'S', 'M', 1, 4, 2, 0, 0, 0, 0, 0}));
}

TEST(SimHello, DecodesAndRefusesMalformedHellos) {
    const Bytes good{'E', 'M', 'S', 'M', 1, 2, 0, 0, 0, 0, 0, 0};
    auto h = decode_hello(good);
    ASSERT_TRUE(h);
    EXPECT_EQ(h->service, SimService::kGpio);
    EXPECT_EQ(h->role, SimRole::kPeer);

    EXPECT_EQ(decode_hello(Bytes(good.begin(), good.end() - 1)).error().code, ErrorCode::kWrongLength);
    Bytes b = good;
    b[0] = 'X';
    EXPECT_EQ(decode_hello(b).error().code, ErrorCode::kBadMagic);
    b = good;
    b[5] = 0;
    EXPECT_STREQ(decode_hello(b).error().field, "Hello.service");
    b[5] = 5;
    EXPECT_STREQ(decode_hello(b).error().field, "Hello.service");
    b = good;
    b[6] = 3;
    EXPECT_STREQ(decode_hello(b).error().field, "Hello.role");
    b = good;
    b[11] = 1;
    EXPECT_EQ(decode_hello(b).error().code, ErrorCode::kBadMagic);
    b = good;
    b[4] = 9;  // another version decodes; the server refuses it
    ASSERT_TRUE(decode_hello(b));
    EXPECT_EQ(check_hello(*decode_hello(b), SimService::kGpio), WelcomeStatus::kBadVersion);
    EXPECT_EQ(check_hello(*decode_hello(good), SimService::kCan), WelcomeStatus::kWrongService);
    EXPECT_EQ(check_hello(*decode_hello(good), SimService::kGpio), WelcomeStatus::kOk);
}

TEST(SimWelcome, RoundTripsTextAndChecksTheLength) {
    const std::string bytes = encode_welcome(Welcome{1, SimService::kCan, WelcomeStatus::kRoleTaken, "busy"});
    const Bytes expected{'E', 'M', 'S', 'W', 1, 1, 3, 0, 4, 0, 0, 0, 'b', 'u', 's', 'y'};
    EXPECT_EQ(Bytes(bytes.begin(), bytes.end()), expected);
    auto w = decode_welcome(expected);
    ASSERT_TRUE(w);
    EXPECT_EQ(w->status, WelcomeStatus::kRoleTaken);
    EXPECT_EQ(w->text, "busy");

    Bytes b = expected;
    b.pop_back();  // n says 4, 3 follow
    EXPECT_EQ(decode_welcome(b).error().code, ErrorCode::kWrongLength);
    b = expected;
    b[6] = 5;
    EXPECT_STREQ(decode_welcome(b).error().field, "Welcome.status");
    b = expected;
    b[8] = 241;
    EXPECT_STREQ(decode_welcome(b).error().field, "Welcome.text_length");
    EXPECT_EQ(decode_welcome(Bytes{'E', 'M', 'S', 'W'}).error().code, ErrorCode::kWrongLength);

    // Text is cut at the documented maximum.
    const std::string long_text(500, 'x');
    EXPECT_EQ(encode_welcome(Welcome{1, SimService::kCan, WelcomeStatus::kRefused, long_text}).size(),
              kWelcomeHeaderBytes + kWelcomeTextMax);
}

}  // namespace
}  // namespace emask::protocol::sim
