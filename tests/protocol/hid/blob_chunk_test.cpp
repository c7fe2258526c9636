// BlobChunk (docs/protocol.md §1.9) and the host's BlobReceiver.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "emask/protocol/crc32.hpp"
#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/blob_receiver.hpp"
#include "test_util.hpp"

namespace emask::protocol::hid {
namespace {

using test::Bytes;
using test::encoded;
using test::expect_error;
using test::report;

const Bytes kGolden =
    report({0x04, 0x33, 0x00, 0x00, 0x00, 0x01, 0x00, 0x05, 0x00, 'h', 'e', 'l', 'l', 'o'}, 64);

BlobChunk golden() {
    BlobChunk c;
    c.blob_id = 0x0033;
    c.offset = 0x00010000;
    c.length = 5;
    std::copy_n("hello", 5, c.data.begin());
    return c;
}

TEST(HidBlobChunk, GoldenBothWays) {
    EXPECT_EQ(encoded(golden(), 64), kGolden);
    auto d = decode_blob_chunk(kGolden);
    ASSERT_TRUE(d.ok()) << d.error().message();
    EXPECT_EQ(*d, golden());
}

TEST(HidBlobChunk, FullChunksAtBothSizes) {
    // 55 data bytes fill 64 bytes exactly; 1015 fill 1024.
    for (std::size_t n : {std::size_t{64}, std::size_t{1024}}) {
        const std::size_t len = n - 9;
        Bytes g = {0x04,
                   0xFF,
                   0xFF,
                   0xFF,
                   0xFF,
                   0xFF,
                   0xFF,
                   static_cast<std::uint8_t>(len),
                   static_cast<std::uint8_t>(len >> 8)};
        for (std::size_t i = 0; i < len; ++i) g.push_back(static_cast<std::uint8_t>(i * 7 + 1));
        ASSERT_EQ(g.size(), n);
        // offset 0xFFFFFFFF + len > 2^32: refused; fix offset so it ends exactly at 2^32.
        const auto offset = static_cast<std::uint32_t>((std::uint64_t{1} << 32) - len);
        expect_error(decode_blob_chunk(g), ErrorCode::kInconsistent, "BlobChunk.offset", 3);
        g[3] = static_cast<std::uint8_t>(offset), g[4] = static_cast<std::uint8_t>(offset >> 8);
        g[5] = static_cast<std::uint8_t>(offset >> 16), g[6] = static_cast<std::uint8_t>(offset >> 24);
        auto d = decode_blob_chunk(g);
        ASSERT_TRUE(d.ok()) << d.error().message();
        EXPECT_EQ(d->length, len);
        EXPECT_EQ(d->offset, offset);
        EXPECT_EQ(encoded(*d, n), g);
        // One byte more than fits.
        g[7] = static_cast<std::uint8_t>(len + 1);
        expect_error(decode_blob_chunk(g), ErrorCode::kInconsistent, "BlobChunk.length", 7);
        BlobChunk c = *d;
        c.length = static_cast<std::uint16_t>(len + 1);
        c.offset = 0;
        Bytes out(n);
        expect_error(encode(c, out), ErrorCode::kInconsistent, "BlobChunk.length", 7);
    }
}

TEST(HidBlobChunk, EmptyChunkAtTheTop) {
    // length 0 at offset 0xFFFFFFFF: ends at 2^32 - 1, allowed.
    const Bytes g = report({0x04, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0xFF, 0x00, 0x00}, 64);
    BlobChunk c;
    c.offset = 0xFFFFFFFF;
    EXPECT_EQ(encoded(c, 64), g);
    EXPECT_EQ(*decode_blob_chunk(g), c);
    c.length = 2;  // would end past 2^32
    Bytes out(64);
    expect_error(encode(c, out), ErrorCode::kInconsistent, "BlobChunk.offset", 3);
}

TEST(HidBlobChunk, WrongLengthsIdsAndPadding) {
    for (std::size_t n : test::kBadLengths) {
        Bytes b = kGolden;
        b.resize(n, 0);
        expect_error(decode_blob_chunk(b), ErrorCode::kWrongLength, "BlobChunk", n);
        Bytes out(n);
        expect_error(encode(golden(), out), ErrorCode::kWrongLength, "BlobChunk", n);
    }
    Bytes b = kGolden;
    b[0] = 0x03;
    expect_error(decode_blob_chunk(b), ErrorCode::kUnknownReport, "BlobChunk.report_id", 0);
    b = kGolden;
    b[14] = 0x01;  // first byte after "hello"
    expect_error(decode_blob_chunk(b), ErrorCode::kBadMagic, "BlobChunk.padding", 14);
    b = kGolden;
    b[63] = 0x01;
    expect_error(decode_blob_chunk(b), ErrorCode::kBadMagic, "BlobChunk.padding", 63);
}

// --- BlobReceiver -------------------------------------------------------------

struct Blob {
    std::vector<std::uint8_t> bytes;
    FetchBlobReply info;
};

Blob make_blob(std::size_t n) {
    Blob b;
    b.bytes.resize(n);
    for (std::size_t i = 0; i < n; ++i) b.bytes[i] = static_cast<std::uint8_t>((i * 31) ^ (i >> 3));
    b.info = FetchBlobReply{7, static_cast<std::uint32_t>(n), crc32(b.bytes)};
    return b;
}

BlobChunk chunk_of(const Blob& b, std::uint32_t offset, std::uint16_t length) {
    BlobChunk c;
    c.blob_id = b.info.blob_id;
    c.offset = offset;
    c.length = length;
    std::copy_n(b.bytes.begin() + offset, length, c.data.begin());
    return c;
}

TEST(HidBlobReceiver, InOrderTransferCompletesWithCrc) {
    const Blob blob = make_blob(200);
    BlobReceiver rx;
    rx.begin(blob.info);
    std::vector<std::uint8_t> out;
    for (std::uint32_t off = 0; off < 200; off += 55) {
        const auto len = static_cast<std::uint16_t>(std::min<std::uint32_t>(55, 200 - off));
        const BlobChunk c = chunk_of(blob, off, len);
        const auto r = rx.accept(c);
        out.insert(out.end(), c.data_bytes().begin(), c.data_bytes().end());
        EXPECT_EQ(r, off + len < 200 ? BlobReceiver::Outcome::kAppended : BlobReceiver::Outcome::kComplete);
    }
    EXPECT_EQ(out, blob.bytes);
    EXPECT_FALSE(rx.active());
}

TEST(HidBlobReceiver, LostChunkThenResume) {
    const Blob blob = make_blob(150);
    BlobReceiver rx;
    rx.begin(blob.info);
    EXPECT_EQ(rx.accept(chunk_of(blob, 0, 55)), BlobReceiver::Outcome::kAppended);
    // The chunk at 55 is lost; the one at 110 shows the gap.
    EXPECT_EQ(rx.accept(chunk_of(blob, 110, 40)), BlobReceiver::Outcome::kGap);
    EXPECT_EQ(rx.resume_offset(), 55U);
    // fetch-blob(55) answers with the same length and CRC under a new blob id.
    FetchBlobReply again = blob.info;
    again.blob_id = 8;
    EXPECT_TRUE(rx.resume(again));
    BlobChunk c = chunk_of(blob, 55, 55);
    EXPECT_EQ(rx.accept(c), BlobReceiver::Outcome::kNotOurs);  // still tagged 7
    c.blob_id = 8;
    EXPECT_EQ(rx.accept(c), BlobReceiver::Outcome::kAppended);
    EXPECT_EQ(rx.accept(c), BlobReceiver::Outcome::kDuplicate);
    c = chunk_of(blob, 110, 40);
    c.blob_id = 8;
    EXPECT_EQ(rx.accept(c), BlobReceiver::Outcome::kComplete);
}

TEST(HidBlobReceiver, ChangedBlobCannotResume) {
    const Blob blob = make_blob(100);
    BlobReceiver rx;
    rx.begin(blob.info);
    EXPECT_EQ(rx.accept(chunk_of(blob, 0, 50)), BlobReceiver::Outcome::kAppended);
    FetchBlobReply changed = blob.info;
    changed.crc32 ^= 1;
    EXPECT_FALSE(rx.resume(changed));
    changed = blob.info;
    changed.total_length += 1;
    EXPECT_FALSE(rx.resume(changed));
    EXPECT_EQ(rx.resume_offset(), 50U);
}

TEST(HidBlobReceiver, CorruptDataFailsTheCrc) {
    const Blob blob = make_blob(60);
    BlobReceiver rx;
    rx.begin(blob.info);
    EXPECT_EQ(rx.accept(chunk_of(blob, 0, 55)), BlobReceiver::Outcome::kAppended);
    BlobChunk last = chunk_of(blob, 55, 5);
    last.data[2] ^= 0x40;
    EXPECT_EQ(rx.accept(last), BlobReceiver::Outcome::kCrcMismatch);
}

TEST(HidBlobReceiver, OverrunAndIdle) {
    const Blob blob = make_blob(10);
    BlobReceiver rx;
    EXPECT_EQ(rx.accept(chunk_of(blob, 0, 10)), BlobReceiver::Outcome::kNotOurs);  // not started
    rx.begin(blob.info);
    BlobChunk c = chunk_of(blob, 0, 10);
    c.length = 11;
    EXPECT_EQ(rx.accept(c), BlobReceiver::Outcome::kOverrun);
    EXPECT_EQ(rx.accept(chunk_of(blob, 0, 10)), BlobReceiver::Outcome::kComplete);
}

TEST(HidBlobReceiver, EmptyBlobCompletesOnAnEmptyChunk) {
    const Blob blob = make_blob(0);
    EXPECT_EQ(blob.info.crc32, 0U);
    BlobReceiver rx;
    rx.begin(blob.info);
    BlobChunk c;
    c.blob_id = blob.info.blob_id;
    EXPECT_EQ(rx.accept(c), BlobReceiver::Outcome::kComplete);
}

}  // namespace
}  // namespace emask::protocol::hid
