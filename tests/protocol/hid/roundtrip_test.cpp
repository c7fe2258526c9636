// Property tests: randomized valid messages (fixed seeds) round-trip exactly
// at both report sizes, and single-byte corruptions are either refused or
// decode to a message that re-encodes to the corrupted bytes (no
// non-canonical acceptance).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "emask/protocol/hid/hid.hpp"
#include "emask/protocol/hid/random_messages.hpp"
#include "test_util.hpp"

namespace emask::protocol::hid {
namespace {

using test::Bytes;

constexpr int kIterations = 2000;

template <typename T, typename Make, typename Decode>
void round_trip(std::uint32_t seed, Make make, Decode decode) {
    RandomMessages rnd(seed);
    std::mt19937 mutate(seed ^ 0x5EEDU);
    for (ReportSize size : kReportSizes) {
        const std::size_t n = report_bytes(size);
        for (int i = 0; i < kIterations; ++i) {
            const T value = make(rnd, size);
            Bytes bytes(n, 0xEE);
            auto written = encode(value, MutableByteSpan(bytes));
            ASSERT_TRUE(written.ok()) << "iteration " << i << ": " << written.error().message();
            ASSERT_EQ(*written, n);
            auto decoded = decode(ByteSpan(bytes));
            ASSERT_TRUE(decoded.ok()) << "iteration " << i << ": " << decoded.error().message();
            ASSERT_TRUE(*decoded == value) << "iteration " << i;
            Bytes again(n, 0x11);
            ASSERT_TRUE(encode(*decoded, MutableByteSpan(again)).ok());
            ASSERT_EQ(again, bytes) << "iteration " << i;

            // A flipped byte: refused, or accepted only if canonical.
            Bytes bad = bytes;
            const std::size_t at = mutate() % n;
            bad[at] = static_cast<std::uint8_t>(bad[at] ^ (1U + mutate() % 255U));
            auto d2 = decode(ByteSpan(bad));
            if (d2.ok()) {
                Bytes re(n);
                ASSERT_TRUE(encode(*d2, MutableByteSpan(re)).ok());
                ASSERT_EQ(re, bad) << "non-canonical acceptance at byte " << at;
            }
            // Truncated and extended copies are always refused.
            Bytes shorter(bytes.begin(), bytes.end() - 1);
            ASSERT_EQ(decode(ByteSpan(shorter)).error().code, ErrorCode::kWrongLength);
            Bytes longer = bytes;
            longer.push_back(0);
            ASSERT_EQ(decode(ByteSpan(longer)).error().code, ErrorCode::kWrongLength);
        }
    }
}

TEST(HidRoundTrip, CentroidFrame) {
    round_trip<CentroidFrame>(
        1, [](RandomMessages& r, ReportSize s) { return r.centroid_frame(s); }, decode_centroid_frame);
}

TEST(HidRoundTrip, Status) {
    round_trip<Status>(
        2, [](RandomMessages& r, ReportSize) { return r.status(); }, decode_status);
}

TEST(HidRoundTrip, Reply) {
    round_trip<Reply>(
        3, [](RandomMessages& r, ReportSize s) { return r.reply(s); }, decode_reply);
}

TEST(HidRoundTrip, BlobChunk) {
    round_trip<BlobChunk>(
        4, [](RandomMessages& r, ReportSize s) { return r.blob_chunk(s); }, decode_blob_chunk);
}

TEST(HidRoundTrip, Command) {
    round_trip<Command>(
        5, [](RandomMessages& r, ReportSize s) { return r.command(s); }, decode_command);
}

TEST(HidRoundTrip, EveryOpcodeIsGenerated) {
    RandomMessages rnd(6);
    std::vector<int> seen(kLastOpcode + 1, 0);
    for (int i = 0; i < 1000; ++i)
        ++seen[static_cast<std::size_t>(opcode_of(rnd.command(ReportSize::kFullSpeed).args))];
    for (int op = kFirstOpcode; op <= kLastOpcode; ++op)
        EXPECT_GT(seen[static_cast<std::size_t>(op)], 0) << op;
}

TEST(HidRoundTrip, InputReportDispatcher) {
    RandomMessages rnd(7);
    for (ReportSize size : kReportSizes) {
        const std::size_t n = report_bytes(size);
        for (int i = 0; i < 500; ++i) {
            InputReport in;
            switch (i % 4) {
                case 0: in = rnd.centroid_frame(size); break;
                case 1: in = rnd.status(); break;
                case 2: in = rnd.reply(size); break;
                default: in = rnd.blob_chunk(size); break;
            }
            Bytes bytes(n);
            ASSERT_TRUE(encode(in, MutableByteSpan(bytes)).ok());
            auto d = decode_input_report(bytes);
            ASSERT_TRUE(d.ok()) << d.error().message();
            ASSERT_EQ(d->index(), in.index());
            ASSERT_TRUE(*d == in);
        }
    }
}

// The typed payloads round-trip through a Reply at both sizes.
template <typename P, typename Make, typename Decode>
void payload_round_trip(std::uint32_t seed, Make make, Decode decode) {
    RandomMessages rnd(seed);
    for (ReportSize size : kReportSizes) {
        for (int i = 0; i < kIterations; ++i) {
            const P value = make(rnd, size);
            Bytes payload(reply_payload_capacity(size), 0xEE);
            auto n = encode(value, MutableByteSpan(payload));
            ASSERT_TRUE(n.ok()) << n.error().message();
            payload.resize(*n);
            auto d = decode(ByteSpan(payload));
            ASSERT_TRUE(d.ok()) << d.error().message();
            ASSERT_TRUE(*d == value);
            Bytes again(*n);
            ASSERT_EQ(*encode(*d, MutableByteSpan(again)), *n);
            ASSERT_EQ(again, payload);
            // One byte short or long is always refused.
            ASSERT_FALSE(decode(ByteSpan(payload).first(*n - 1)).ok());
            Bytes longer = payload;
            longer.push_back(0);
            ASSERT_FALSE(decode(ByteSpan(longer)).ok());
        }
    }
}

TEST(HidRoundTrip, InfoReplyPayload) {
    payload_round_trip<InfoReply>(
        8, [](RandomMessages& r, ReportSize) { return r.info_reply(); }, decode_info_reply);
}

TEST(HidRoundTrip, SessionListPayload) {
    payload_round_trip<SessionList>(
        9, [](RandomMessages& r, ReportSize s) { return r.session_list(s); }, decode_session_list);
}

TEST(HidRoundTrip, FetchBlobReplyPayload) {
    payload_round_trip<FetchBlobReply>(
        10, [](RandomMessages& r, ReportSize) { return r.fetch_blob_reply(); }, decode_fetch_blob_reply);
}

TEST(HidRoundTrip, RandomMessagesAreReproducible) {
    RandomMessages a(42), b(42), c(43);
    for (int i = 0; i < 50; ++i) {
        EXPECT_TRUE(a.centroid_frame(ReportSize::kHighSpeed) == b.centroid_frame(ReportSize::kHighSpeed));
    }
    EXPECT_NE(a.uniform(0, ~std::uint64_t{0}), c.uniform(0, ~std::uint64_t{0}));
    // Bounds of uniform() and edgy().
    for (int i = 0; i < 1000; ++i) {
        const auto u = a.uniform(5, 9);
        EXPECT_GE(u, 5U);
        EXPECT_LE(u, 9U);
        const auto e = a.edgy(5, 9);
        EXPECT_GE(e, 5U);
        EXPECT_LE(e, 9U);
    }
}

}  // namespace
}  // namespace emask::protocol::hid
