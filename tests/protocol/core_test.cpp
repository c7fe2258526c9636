// Tests of the shared protocol core: CRC-32 and the bounds-checked byte access.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string_view>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/crc32.hpp"
#include "emask/protocol/error.hpp"

namespace emask::protocol {
namespace {

ByteSpan as_bytes(std::string_view s) { return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}; }

TEST(Crc32, MatchesTheStandardCheckValue) {
    // The CRC-32/ISO-HDLC check value from the CRC catalogue.
    EXPECT_EQ(crc32(as_bytes("123456789")), 0xCBF43926U);
    EXPECT_EQ(crc32(ByteSpan{}), 0x00000000U);
    EXPECT_EQ(crc32(as_bytes("a")), 0xE8B7BE43U);
}

TEST(Crc32, IncrementalEqualsOneShot) {
    const auto all = as_bytes("The quick brown fox jumps over the lazy dog");
    EXPECT_EQ(crc32(all), 0x414FA339U);
    for (std::size_t split = 0; split <= all.size(); ++split) {
        EXPECT_EQ(crc32_update(crc32(all.first(split)), all.subspan(split)), crc32(all)) << split;
    }
}

TEST(ByteReader, ReadsLittleEndianAndStopsAtTheEnd) {
    const std::array<std::uint8_t, 7> bytes{0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07};
    ByteReader r(bytes);
    std::uint32_t a = 0;
    ASSERT_TRUE(r.read(a));
    EXPECT_EQ(a, 0x04030201U);
    std::uint32_t b = 0xDEADBEEF;
    EXPECT_FALSE(r.read(b));  // only 3 bytes left
    EXPECT_EQ(b, 0xDEADBEEFU) << "a failed read leaves the output untouched";
    EXPECT_EQ(r.offset(), 4U);
    std::uint16_t c = 0;
    ASSERT_TRUE(r.read(c));
    EXPECT_EQ(c, 0x0605);
    std::uint8_t d = 0;
    ASSERT_TRUE(r.read(d));
    EXPECT_EQ(d, 0x07);
    EXPECT_FALSE(r.read(d));
    EXPECT_EQ(r.remaining(), 0U);
}

TEST(ByteReader, SignedValuesSignExtend) {
    const std::array<std::uint8_t, 2> bytes{0xFE, 0xFF};
    ByteReader r(bytes);
    std::int16_t v = 0;
    ASSERT_TRUE(r.read(v));
    EXPECT_EQ(v, -2);
}

TEST(ByteWriter, WritesLittleEndianAndRefusesOverflow) {
    std::array<std::uint8_t, 5> out{};
    ByteWriter w(out);
    ASSERT_TRUE(w.write<std::uint32_t>(0xA1B2C3D4U));
    EXPECT_FALSE(w.write<std::uint16_t>(0x1234));
    ASSERT_TRUE(w.write<std::int8_t>(-1));
    EXPECT_EQ(out, (std::array<std::uint8_t, 5>{0xD4, 0xC3, 0xB2, 0xA1, 0xFF}));
    EXPECT_FALSE(w.zeros(1));
}

TEST(DecodeError, MessageNamesFieldOffsetAndCode) {
    const DecodeError e = fail(ErrorCode::kBadCrc, "BlobChunk.crc", 12);
    EXPECT_EQ(e.message(), "BlobChunk.crc at byte 12: bad-crc");
    const Result<int> r = e;
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kBadCrc);
    const Result<int> good = 5;
    ASSERT_TRUE(good.ok());
    EXPECT_EQ(*good, 5);
}

}  // namespace
}  // namespace emask::protocol
