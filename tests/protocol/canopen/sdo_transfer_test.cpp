// SDO client and server state machines, end to end in memory and against
// hand-written server replies: expedited and segmented, upload and download,
// toggle / index / size checks, aborts, timeouts, buffer limits.
#include <gtest/gtest.h>

#include <map>
#include <numeric>
#include <utility>
#include <vector>

#include "emask/protocol/canopen/sdo.hpp"
#include "emask/protocol/canopen/sdo_client.hpp"
#include "emask/protocol/canopen/sdo_server.hpp"
#include "test_util.hpp"

namespace emask::protocol::canopen {
namespace {

using test::fails_with;
using test::frame;

constexpr std::uint8_t kNode = 5;
constexpr std::size_t kServerBuffer = 128;

// A small dictionary: objects are byte strings with access rights.
class MemoryDictionary : public ObjectDictionary {
public:
    struct Object {
        std::vector<std::uint8_t> value;
        bool readable = true;
        bool writable = true;
    };

    void put(std::uint16_t index, std::uint8_t sub, std::vector<std::uint8_t> value, bool readable = true,
             bool writable = true) {
        objects_[{index, sub}] = Object{std::move(value), readable, writable};
    }
    const std::vector<std::uint8_t>& get(std::uint16_t index, std::uint8_t sub) {
        return objects_.at({index, sub}).value;
    }
    int writes = 0;

    SdoAbortCode read(std::uint16_t index, std::uint8_t sub, MutableByteSpan out,
                      std::size_t& size) override {
        auto it = objects_.find({index, sub});
        if (it == objects_.end()) return SdoAbortCode::kObjectDoesNotExist;
        if (!it->second.readable) return SdoAbortCode::kWriteOnly;
        if (it->second.value.size() > out.size()) return SdoAbortCode::kOutOfMemory;
        std::copy(it->second.value.begin(), it->second.value.end(), out.begin());
        size = it->second.value.size();
        return SdoAbortCode::kNone;
    }

    SdoAbortCode write(std::uint16_t index, std::uint8_t sub, ByteSpan value) override {
        auto it = objects_.find({index, sub});
        if (it == objects_.end()) return SdoAbortCode::kObjectDoesNotExist;
        if (!it->second.writable) return SdoAbortCode::kReadOnly;
        ++writes;
        it->second.value.assign(value.begin(), value.end());
        return SdoAbortCode::kNone;
    }

private:
    std::map<std::pair<std::uint16_t, std::uint8_t>, Object> objects_;
};

std::vector<std::uint8_t> pattern(std::size_t n) {
    std::vector<std::uint8_t> v(n);
    std::iota(v.begin(), v.end(), std::uint8_t{0x30});
    return v;
}

struct Bench {
    MemoryDictionary dictionary;
    std::array<std::uint8_t, kServerBuffer> server_buffer{};
    SdoServer server{kNode, dictionary, server_buffer};
    SdoClient client{kNode};
    std::vector<CanFrame> requests;  // every frame the client sent

    // Runs the transfer whose first request is `first` to its end.
    SdoStep run(const CanFrame& first) {
        CanFrame request = first;
        for (int i = 0; i < 1000; ++i) {
            requests.push_back(request);
            auto reply = server.on_frame(request);
            if (!reply) {
                ADD_FAILURE() << "server did not answer";
                return {};
            }
            SdoStep step = client.on_frame(*reply);
            if (step.status != SdoStatus::kSend) return step;
            request = *step.frame;
        }
        ADD_FAILURE() << "transfer did not end";
        return {};
    }
};

// ------------------------------------------------------------ end to end ---

class canopen_SdoEndToEnd : public ::testing::TestWithParam<std::size_t> {};

TEST_P(canopen_SdoEndToEnd, UploadReturnsTheValue) {
    const std::size_t n = GetParam();
    Bench bench;
    bench.dictionary.put(0x2000, 1, pattern(n));
    std::array<std::uint8_t, kServerBuffer> buffer{};
    auto first = bench.client.start_upload(0x2000, 1, buffer);
    ASSERT_TRUE(first.ok());
    const SdoStep step = bench.run(*first);
    ASSERT_EQ(step.status, SdoStatus::kDone) << to_string(step.abort_code);
    EXPECT_EQ(step.size, n);
    EXPECT_TRUE(step.size_exact);
    EXPECT_EQ(std::vector<std::uint8_t>(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n)),
              pattern(n));
    EXPECT_FALSE(bench.client.busy());
    EXPECT_FALSE(bench.server.busy());
    // 1 initiate + ceil(n / 7) segment requests when segmented
    const std::size_t expected_requests = n <= 4 ? 1 : 1 + (n + 6) / 7;
    EXPECT_EQ(bench.requests.size(), expected_requests);
}

TEST_P(canopen_SdoEndToEnd, DownloadStoresTheValue) {
    const std::size_t n = GetParam();
    Bench bench;
    bench.dictionary.put(0x2000, 1, {});
    const auto value = pattern(n);
    auto first = bench.client.start_download(0x2000, 1, value);
    ASSERT_TRUE(first.ok());
    const SdoStep step = bench.run(*first);
    ASSERT_EQ(step.status, SdoStatus::kDone) << to_string(step.abort_code);
    EXPECT_EQ(bench.dictionary.get(0x2000, 1), value);
    EXPECT_EQ(bench.dictionary.writes, 1) << "one write() per transfer";
    EXPECT_FALSE(bench.client.busy());
    EXPECT_FALSE(bench.server.busy());
    const std::size_t expected_requests = n <= 4 ? 1 : 1 + (n + 6) / 7;
    EXPECT_EQ(bench.requests.size(), expected_requests);
}

INSTANTIATE_TEST_SUITE_P(Sizes, canopen_SdoEndToEnd,
                         ::testing::Values(1, 2, 3, 4, 5, 7, 8, 14, 15, 100, kServerBuffer));

TEST(canopen_SdoTransfer, SegmentedDownloadFramesAreExact) {
    Bench bench;
    bench.dictionary.put(0x1008, 0, {});
    const std::vector<std::uint8_t> value = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
    auto first = bench.client.start_download(0x1008, 0, value);
    ASSERT_TRUE(first.ok());
    ASSERT_EQ(bench.run(*first).status, SdoStatus::kDone);
    ASSERT_EQ(bench.requests.size(), 3U);
    EXPECT_EQ(bench.requests[0], frame(0x605, {0x21, 0x08, 0x10, 0x00, 0x0A, 0x00, 0x00, 0x00}));
    EXPECT_EQ(bench.requests[1], frame(0x605, {0x00, 0, 1, 2, 3, 4, 5, 6}));
    EXPECT_EQ(bench.requests[2], frame(0x605, {0x19, 7, 8, 9, 0, 0, 0, 0}));  // t = 1, n = 4, c = 1
}

TEST(canopen_SdoTransfer, ExpeditedDownloadFrameIsExact) {
    Bench bench;
    bench.dictionary.put(0x6060, 0, {0});
    const std::uint8_t mode[1] = {0x03};
    auto first = bench.client.start_download(0x6060, 0, mode);
    ASSERT_TRUE(first.ok());
    EXPECT_EQ(*first, frame(0x605, {0x2F, 0x60, 0x60, 0x00, 0x03, 0, 0, 0}));
    auto reply = bench.server.on_frame(*first);
    ASSERT_TRUE(reply.has_value());
    EXPECT_EQ(*reply, frame(0x585, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
    EXPECT_EQ(bench.client.on_frame(*reply).status, SdoStatus::kDone);
}

TEST(canopen_SdoTransfer, SegmentedUploadServerFramesAreExact) {
    Bench bench;
    bench.dictionary.put(0x1008, 0, {'e', 'm', 'a', 's', 'k', '-', 'd', 'r', 'v'});
    auto r0 = bench.server.on_frame(frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}));
    ASSERT_TRUE(r0.has_value());
    EXPECT_EQ(*r0, frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x09, 0x00, 0x00, 0x00}));
    auto r1 = bench.server.on_frame(frame(0x605, {0x60, 0, 0, 0, 0, 0, 0, 0}));
    ASSERT_TRUE(r1.has_value());
    EXPECT_EQ(*r1, frame(0x585, {0x00, 'e', 'm', 'a', 's', 'k', '-', 'd'}));
    auto r2 = bench.server.on_frame(frame(0x605, {0x70, 0, 0, 0, 0, 0, 0, 0}));
    ASSERT_TRUE(r2.has_value());
    EXPECT_EQ(*r2, frame(0x585, {0x1B, 'r', 'v', 0, 0, 0, 0, 0}));  // t = 1, n = 5, c = 1
    EXPECT_FALSE(bench.server.busy());
}

// ------------------------------------------------- buffer limits / sizes ---

TEST(canopen_SdoTransfer, DownloadLargerThanServerBufferAborts) {
    Bench bench;
    bench.dictionary.put(0x2000, 1, {});
    const auto value = pattern(kServerBuffer + 1);
    auto first = bench.client.start_download(0x2000, 1, value);
    ASSERT_TRUE(first.ok());
    const SdoStep step = bench.run(*first);
    EXPECT_EQ(step.status, SdoStatus::kAborted);
    EXPECT_EQ(step.abort_code, SdoAbortCode::kLengthMismatch);
    EXPECT_FALSE(step.frame.has_value()) << "the server aborted, the client sends nothing";
    EXPECT_EQ(bench.requests.size(), 1U) << "refused at the initiate";
    EXPECT_EQ(bench.dictionary.writes, 0);
}

TEST(canopen_SdoTransfer, UploadLargerThanClientBufferAborts) {
    for (std::size_t n : {4U, 12U}) {  // expedited and segmented replies
        Bench bench;
        bench.dictionary.put(0x2000, 1, pattern(n));
        std::array<std::uint8_t, 3> small{};
        auto first = bench.client.start_upload(0x2000, 1, small);
        ASSERT_TRUE(first.ok());
        const SdoStep step = bench.run(*first);
        EXPECT_EQ(step.status, SdoStatus::kAborted) << n;
        EXPECT_EQ(step.abort_code, SdoAbortCode::kLengthMismatch) << n;
        ASSERT_TRUE(step.frame.has_value());
        EXPECT_EQ(*step.frame, frame(0x605, {0x80, 0x00, 0x20, 0x01, 0x10, 0x00, 0x07, 0x06}));
        EXPECT_FALSE(bench.client.busy());
    }
}

TEST(canopen_SdoTransfer, UploadExactlyTheClientBufferSucceeds) {
    Bench bench;
    bench.dictionary.put(0x2000, 1, pattern(21));
    std::array<std::uint8_t, 21> exact{};
    auto first = bench.client.start_upload(0x2000, 1, exact);
    ASSERT_TRUE(first.ok());
    const SdoStep step = bench.run(*first);
    ASSERT_EQ(step.status, SdoStatus::kDone);
    EXPECT_EQ(step.size, 21U);
}

TEST(canopen_SdoTransfer, UploadWithoutSizeIndication) {
    // Segmented reply with s = 0: the client collects until c = 1.
    SdoClient client(kNode);
    std::array<std::uint8_t, 16> buffer{};
    ASSERT_TRUE(client.start_upload(0x1008, 0, buffer).ok());
    SdoStep s1 = client.on_frame(frame(0x585, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}));
    ASSERT_EQ(s1.status, SdoStatus::kSend);
    EXPECT_EQ(*s1.frame, frame(0x605, {0x60, 0, 0, 0, 0, 0, 0, 0}));
    SdoStep s2 = client.on_frame(frame(0x585, {0x00, 1, 2, 3, 4, 5, 6, 7}));
    ASSERT_EQ(s2.status, SdoStatus::kSend);
    EXPECT_EQ(*s2.frame, frame(0x605, {0x70, 0, 0, 0, 0, 0, 0, 0}));
    SdoStep s3 = client.on_frame(frame(0x585, {0x1D, 8, 0, 0, 0, 0, 0, 0}));  // t = 1, n = 6, c = 1
    ASSERT_EQ(s3.status, SdoStatus::kDone);
    EXPECT_EQ(s3.size, 8U);
    EXPECT_TRUE(s3.size_exact);
    EXPECT_EQ(buffer[7], 8);
}

TEST(canopen_SdoTransfer, ExpeditedUploadWithoutSize) {
    SdoClient client(kNode);
    std::array<std::uint8_t, 2> buffer{};
    ASSERT_TRUE(client.start_upload(0x6041, 0, buffer).ok());
    SdoStep step = client.on_frame(frame(0x585, {0x42, 0x41, 0x60, 0x00, 0x37, 0x06, 0x00, 0x00}));
    ASSERT_EQ(step.status, SdoStatus::kDone);
    EXPECT_EQ(step.size, 2U);
    EXPECT_FALSE(step.size_exact);
    EXPECT_EQ(buffer[0], 0x37);
    EXPECT_EQ(buffer[1], 0x06);
}

TEST(canopen_SdoTransfer, SegmentsDisagreeingWithTheIndicatedSizeAbort) {
    {  // last segment early: 7 of 10 bytes
        SdoClient client(kNode);
        std::array<std::uint8_t, 16> buffer{};
        ASSERT_TRUE(client.start_upload(0x1008, 0, buffer).ok());
        ASSERT_EQ(client.on_frame(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x0A, 0, 0, 0})).status,
                  SdoStatus::kSend);
        SdoStep step = client.on_frame(frame(0x585, {0x01, 1, 2, 3, 4, 5, 6, 7}));
        EXPECT_EQ(step.status, SdoStatus::kAborted);
        EXPECT_EQ(step.abort_code, SdoAbortCode::kLengthMismatch);
    }
    {  // more than indicated: 7 bytes of 5
        SdoClient client(kNode);
        std::array<std::uint8_t, 16> buffer{};
        ASSERT_TRUE(client.start_upload(0x1008, 0, buffer).ok());
        ASSERT_EQ(client.on_frame(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x05, 0, 0, 0})).status,
                  SdoStatus::kSend);
        SdoStep step = client.on_frame(frame(0x585, {0x00, 1, 2, 3, 4, 5, 6, 7}));
        EXPECT_EQ(step.status, SdoStatus::kAborted);
        EXPECT_EQ(step.abort_code, SdoAbortCode::kLengthMismatch);
    }
    {  // server side: segments exceed the indicated size
        Bench bench;
        bench.dictionary.put(0x2000, 1, {});
        ASSERT_TRUE(bench.server.on_frame(frame(0x605, {0x21, 0x00, 0x20, 0x01, 0x05, 0, 0, 0})).has_value());
        auto reply = bench.server.on_frame(frame(0x605, {0x00, 1, 2, 3, 4, 5, 6, 7}));
        ASSERT_TRUE(reply.has_value());
        EXPECT_EQ(*reply, frame(0x585, {0x80, 0x00, 0x20, 0x01, 0x10, 0x00, 0x07, 0x06}));
        EXPECT_EQ(bench.dictionary.writes, 0);
    }
    {  // server side: last segment before the indicated size
        Bench bench;
        bench.dictionary.put(0x2000, 1, {});
        ASSERT_TRUE(bench.server.on_frame(frame(0x605, {0x21, 0x00, 0x20, 0x01, 0x0A, 0, 0, 0})).has_value());
        auto reply = bench.server.on_frame(frame(0x605, {0x01, 1, 2, 3, 4, 5, 6, 7}));
        ASSERT_TRUE(reply.has_value());
        EXPECT_EQ(*reply, frame(0x585, {0x80, 0x00, 0x20, 0x01, 0x10, 0x00, 0x07, 0x06}));
    }
}

// ------------------------------------------------------ protocol errors ---

TEST(canopen_SdoTransfer, WrongToggleAbortsBothSides) {
    {  // client: first upload segment must have t = 0
        SdoClient client(kNode);
        std::array<std::uint8_t, 16> buffer{};
        ASSERT_TRUE(client.start_upload(0x1008, 0, buffer).ok());
        ASSERT_EQ(client.on_frame(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x0A, 0, 0, 0})).status,
                  SdoStatus::kSend);
        SdoStep step = client.on_frame(frame(0x585, {0x10, 1, 2, 3, 4, 5, 6, 7}));
        EXPECT_EQ(step.status, SdoStatus::kAborted);
        EXPECT_EQ(step.abort_code, SdoAbortCode::kToggleBit);
        ASSERT_TRUE(step.frame.has_value());
        EXPECT_EQ(*step.frame, frame(0x605, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05}));
        EXPECT_FALSE(client.busy());
    }
    {  // client: repeated download segment ack (t = 0 twice)
        SdoClient client(kNode);
        const auto value = pattern(20);
        ASSERT_TRUE(client.start_download(0x1008, 0, value).ok());
        ASSERT_EQ(client.on_frame(frame(0x585, {0x60, 0x08, 0x10, 0x00, 0, 0, 0, 0})).status,
                  SdoStatus::kSend);
        ASSERT_EQ(client.on_frame(frame(0x585, {0x20, 0, 0, 0, 0, 0, 0, 0})).status, SdoStatus::kSend);
        SdoStep step = client.on_frame(frame(0x585, {0x20, 0, 0, 0, 0, 0, 0, 0}));
        EXPECT_EQ(step.status, SdoStatus::kAborted);
        EXPECT_EQ(step.abort_code, SdoAbortCode::kToggleBit);
    }
    {  // server: download segment with t = 1 first
        Bench bench;
        bench.dictionary.put(0x1008, 0, {});
        ASSERT_TRUE(bench.server.on_frame(frame(0x605, {0x21, 0x08, 0x10, 0x00, 0x0A, 0, 0, 0})).has_value());
        auto reply = bench.server.on_frame(frame(0x605, {0x10, 1, 2, 3, 4, 5, 6, 7}));
        ASSERT_TRUE(reply.has_value());
        EXPECT_EQ(*reply, frame(0x585, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05}));
        EXPECT_FALSE(bench.server.busy());
    }
    {  // server: upload segment request with t = 1 first
        Bench bench;
        bench.dictionary.put(0x1008, 0, pattern(10));
        ASSERT_TRUE(bench.server.on_frame(frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})).has_value());
        auto reply = bench.server.on_frame(frame(0x605, {0x70, 0, 0, 0, 0, 0, 0, 0}));
        ASSERT_TRUE(reply.has_value());
        EXPECT_EQ(*reply, frame(0x585, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05}));
    }
}

TEST(canopen_SdoTransfer, WrongIndexOrSubInTheReplyAborts) {
    {
        SdoClient client(kNode);
        std::array<std::uint8_t, 4> buffer{};
        ASSERT_TRUE(client.start_upload(0x6041, 0, buffer).ok());
        SdoStep step = client.on_frame(frame(0x585, {0x4B, 0x64, 0x60, 0x00, 0x37, 0x06, 0, 0}));
        EXPECT_EQ(step.status, SdoStatus::kAborted);
        EXPECT_EQ(step.abort_code, SdoAbortCode::kParameterIncompatible);
        ASSERT_TRUE(step.frame.has_value());
        EXPECT_EQ(*step.frame, frame(0x605, {0x80, 0x41, 0x60, 0x00, 0x43, 0x00, 0x04, 0x06}));
    }
    {
        SdoClient client(kNode);
        const std::uint8_t v[2] = {0x0F, 0x00};
        ASSERT_TRUE(client.start_download(0x6040, 0, v).ok());
        SdoStep step = client.on_frame(frame(0x585, {0x60, 0x40, 0x60, 0x01, 0, 0, 0, 0}));  // sub 1
        EXPECT_EQ(step.status, SdoStatus::kAborted);
        EXPECT_EQ(step.abort_code, SdoAbortCode::kParameterIncompatible);
    }
}

TEST(canopen_SdoTransfer, UnexpectedOrMalformedRepliesAbortWithInvalidCommand) {
    {  // a download ack while uploading
        SdoClient client(kNode);
        std::array<std::uint8_t, 4> buffer{};
        ASSERT_TRUE(client.start_upload(0x6041, 0, buffer).ok());
        SdoStep step = client.on_frame(frame(0x585, {0x60, 0x41, 0x60, 0x00, 0, 0, 0, 0}));
        EXPECT_EQ(step.status, SdoStatus::kAborted);
        EXPECT_EQ(step.abort_code, SdoAbortCode::kInvalidCommand);
        EXPECT_FALSE(step.error.has_value());
    }
    {  // DLC 7
        SdoClient client(kNode);
        std::array<std::uint8_t, 4> buffer{};
        ASSERT_TRUE(client.start_upload(0x6041, 0, buffer).ok());
        SdoStep step = client.on_frame(frame(0x585, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0}));
        EXPECT_EQ(step.status, SdoStatus::kAborted);
        EXPECT_EQ(step.abort_code, SdoAbortCode::kInvalidCommand);
        ASSERT_TRUE(step.error.has_value());
        EXPECT_STREQ(step.error->field, "Sdo.len");
        ASSERT_TRUE(step.frame.has_value());
        EXPECT_EQ(*step.frame, frame(0x605, {0x80, 0x41, 0x60, 0x00, 0x01, 0x00, 0x04, 0x05}));
    }
    {  // server: a segment with no transfer, and a block-transfer request
        Bench bench;
        auto r1 = bench.server.on_frame(frame(0x605, {0x60, 0, 0, 0, 0, 0, 0, 0}));
        ASSERT_TRUE(r1.has_value());
        EXPECT_EQ(*r1, frame(0x585, {0x80, 0x00, 0x00, 0x00, 0x01, 0x00, 0x04, 0x05}));
        auto r2 = bench.server.on_frame(frame(0x605, {0xC6, 0x08, 0x10, 0x00, 0x20, 0, 0, 0}));
        ASSERT_TRUE(r2.has_value());
        EXPECT_EQ(*r2, frame(0x585, {0x80, 0x08, 0x10, 0x00, 0x01, 0x00, 0x04, 0x05}));
        ASSERT_TRUE(bench.server.last_error().has_value());
        EXPECT_STREQ(bench.server.last_error()->field, "Sdo.command");
        auto r3 = bench.server.on_frame(frame(0x605, {0x40, 0x08, 0x10}));  // DLC 3
        ASSERT_TRUE(r3.has_value());
        EXPECT_EQ(*r3, frame(0x585, {0x80, 0x08, 0x10, 0x00, 0x01, 0x00, 0x04, 0x05}));
    }
}

TEST(canopen_SdoTransfer, OtherFramesAreIgnored) {
    SdoClient client(kNode);
    std::array<std::uint8_t, 4> buffer{};
    EXPECT_EQ(client.on_frame(frame(0x585, {0x4B, 0x41, 0x60, 0, 0, 0, 0, 0})).status, SdoStatus::kIgnored)
        << "idle";
    ASSERT_TRUE(client.start_upload(0x6041, 0, buffer).ok());
    EXPECT_EQ(client.on_frame(frame(0x586, {0x4B, 0x41, 0x60, 0, 0, 0, 0, 0})).status, SdoStatus::kIgnored);
    EXPECT_EQ(client.on_frame(frame(0x185, {0x37, 0x06, 0, 0, 0, 0})).status, SdoStatus::kIgnored);
    EXPECT_EQ(client.on_frame(frame(0x585 | kCanRtrFlag, {})).status, SdoStatus::kIgnored);
    EXPECT_EQ(client.on_frame(frame(0x585 | kCanEffFlag, {0x4B, 0x41, 0x60, 0, 0, 0, 0, 0})).status,
              SdoStatus::kIgnored);
    EXPECT_TRUE(client.busy());
    EXPECT_EQ(client.on_frame(frame(0x585, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0, 0})).status,
              SdoStatus::kDone);

    MemoryDictionary dictionary;
    std::array<std::uint8_t, 8> sb{};
    SdoServer server(kNode, dictionary, sb);
    EXPECT_FALSE(server.on_frame(frame(0x606, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0})).has_value());
    EXPECT_FALSE(server.on_frame(frame(0x605 | kCanRtrFlag, {})).has_value());
    EXPECT_FALSE(server.on_frame(frame(0x585, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0})).has_value());
}

// ---------------------------------------------------- aborts and timeouts ---

TEST(canopen_SdoTransfer, ServerAbortMidTransferEndsTheClient) {
    SdoClient client(kNode);
    std::array<std::uint8_t, 32> buffer{};
    ASSERT_TRUE(client.start_upload(0x1008, 0, buffer).ok());
    ASSERT_EQ(client.on_frame(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x14, 0, 0, 0})).status,
              SdoStatus::kSend);
    ASSERT_EQ(client.on_frame(frame(0x585, {0x00, 1, 2, 3, 4, 5, 6, 7})).status, SdoStatus::kSend);
    SdoStep step = client.on_frame(frame(0x585, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x06, 0x06}));
    EXPECT_EQ(step.status, SdoStatus::kAborted);
    EXPECT_EQ(step.abort_code, SdoAbortCode::kHardwareError);
    EXPECT_FALSE(step.frame.has_value());
    EXPECT_FALSE(client.busy());
    EXPECT_TRUE(client.start_upload(0x1008, 0, buffer).ok()) << "usable again";
}

TEST(canopen_SdoTransfer, ClientAbortMidTransferResetsTheServerSilently) {
    Bench bench;
    bench.dictionary.put(0x1008, 0, {});
    ASSERT_TRUE(bench.server.on_frame(frame(0x605, {0x21, 0x08, 0x10, 0x00, 0x14, 0, 0, 0})).has_value());
    ASSERT_TRUE(bench.server.on_frame(frame(0x605, {0x00, 1, 2, 3, 4, 5, 6, 7})).has_value());
    EXPECT_TRUE(bench.server.busy());
    EXPECT_FALSE(
        bench.server.on_frame(frame(0x605, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05})).has_value());
    EXPECT_FALSE(bench.server.busy());
    EXPECT_EQ(bench.dictionary.writes, 0);
}

TEST(canopen_SdoTransfer, TimeoutAbortsWith05040000) {
    SdoClient client(kNode);
    EXPECT_EQ(client.on_timeout().status, SdoStatus::kIgnored);
    const auto value = pattern(20);
    ASSERT_TRUE(client.start_download(0x1008, 0, value).ok());
    ASSERT_EQ(client.on_frame(frame(0x585, {0x60, 0x08, 0x10, 0x00, 0, 0, 0, 0})).status, SdoStatus::kSend);
    SdoStep step = client.on_timeout();
    EXPECT_EQ(step.status, SdoStatus::kAborted);
    EXPECT_EQ(step.abort_code, SdoAbortCode::kTimeout);
    ASSERT_TRUE(step.frame.has_value());
    EXPECT_EQ(*step.frame, frame(0x605, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05}));
    EXPECT_FALSE(client.busy());
    EXPECT_EQ(client.on_timeout().status, SdoStatus::kIgnored);
    EXPECT_EQ(client.on_frame(frame(0x585, {0x20, 0, 0, 0, 0, 0, 0, 0})).status, SdoStatus::kIgnored)
        << "a late reply after the abort is ignored";

    Bench bench;
    EXPECT_FALSE(bench.server.on_timeout().has_value());
    bench.dictionary.put(0x1008, 0, pattern(20));
    ASSERT_TRUE(bench.server.on_frame(frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})).has_value());
    auto abort = bench.server.on_timeout();
    ASSERT_TRUE(abort.has_value());
    EXPECT_EQ(*abort, frame(0x585, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05}));
    EXPECT_FALSE(bench.server.busy());
}

TEST(canopen_SdoTransfer, CallerAbort) {
    SdoClient client(kNode);
    EXPECT_EQ(client.abort(SdoAbortCode::kGeneral).status, SdoStatus::kIgnored);
    std::array<std::uint8_t, 4> buffer{};
    ASSERT_TRUE(client.start_upload(0x6041, 0, buffer).ok());
    SdoStep step = client.abort(SdoAbortCode::kDeviceState);
    EXPECT_EQ(step.status, SdoStatus::kAborted);
    ASSERT_TRUE(step.frame.has_value());
    EXPECT_EQ(*step.frame, frame(0x605, {0x80, 0x41, 0x60, 0x00, 0x22, 0x00, 0x00, 0x08}));
}

// ---------------------------------------------------- dictionary results ---

TEST(canopen_SdoTransfer, DictionaryAbortCodesReachTheClient) {
    Bench bench;
    bench.dictionary.put(0x6041, 0, {0x37, 0x06}, true, false);  // read-only
    bench.dictionary.put(0x6040, 0, {0, 0}, false, true);        // write-only
    const std::uint8_t v[2] = {0x06, 0x00};
    std::array<std::uint8_t, 8> buffer{};

    auto s1 = bench.run(*bench.client.start_download(0x6041, 0, v));
    EXPECT_EQ(s1.status, SdoStatus::kAborted);
    EXPECT_EQ(s1.abort_code, SdoAbortCode::kReadOnly);
    auto s2 = bench.run(*bench.client.start_upload(0x6040, 0, buffer));
    EXPECT_EQ(s2.abort_code, SdoAbortCode::kWriteOnly);
    auto s3 = bench.run(*bench.client.start_upload(0x7000, 0, buffer));
    EXPECT_EQ(s3.abort_code, SdoAbortCode::kObjectDoesNotExist);
    const auto long_value = pattern(30);  // segmented into a read-only object: refused at the end
    auto s4 = bench.run(*bench.client.start_download(0x6041, 0, long_value));
    EXPECT_EQ(s4.abort_code, SdoAbortCode::kReadOnly);
    EXPECT_EQ(bench.dictionary.get(0x6041, 0), (std::vector<std::uint8_t>{0x37, 0x06}));
}

TEST(canopen_SdoTransfer, NewInitiateReplacesARunningTransfer) {
    Bench bench;
    bench.dictionary.put(0x1008, 0, pattern(20));
    bench.dictionary.put(0x6041, 0, {0x37, 0x06});
    ASSERT_TRUE(bench.server.on_frame(frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})).has_value());
    EXPECT_TRUE(bench.server.busy());
    auto reply = bench.server.on_frame(frame(0x605, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}));
    ASSERT_TRUE(reply.has_value());
    EXPECT_EQ(*reply, frame(0x585, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0, 0}));
    EXPECT_FALSE(bench.server.busy());
}

TEST(canopen_SdoTransfer, ZeroLengthValueUploadsSegmented) {
    Bench bench;
    bench.dictionary.put(0x1008, 0, {});
    std::array<std::uint8_t, 4> buffer{};
    auto step = bench.run(*bench.client.start_upload(0x1008, 0, buffer));
    ASSERT_EQ(step.status, SdoStatus::kDone);
    EXPECT_EQ(step.size, 0U);
    ASSERT_EQ(bench.requests.size(), 2U);
}

// ------------------------------------------------------------ start errors ---

TEST(canopen_SdoTransfer, StartErrors) {
    std::array<std::uint8_t, 4> buffer{};
    const std::uint8_t v[1] = {1};
    EXPECT_TRUE(fails_with(SdoClient(0).start_upload(0x1000, 0, buffer), ErrorCode::kFieldOutOfRange,
                           "SdoClient.node"));
    EXPECT_TRUE(fails_with(SdoClient(128).start_download(0x1000, 0, v), ErrorCode::kFieldOutOfRange,
                           "SdoClient.node"));
    EXPECT_TRUE(SdoClient(127).start_download(0x1000, 0, v).ok());
    SdoClient client(kNode);
    EXPECT_TRUE(fails_with(client.start_upload(0x1000, 0, {}), ErrorCode::kWrongLength, "SdoClient.buffer"));
    EXPECT_TRUE(fails_with(client.start_download(0x1000, 0, {}), ErrorCode::kWrongLength, "SdoClient.value"));
    ASSERT_TRUE(client.start_upload(0x1000, 0, buffer).ok());
    EXPECT_TRUE(
        fails_with(client.start_upload(0x1000, 0, buffer), ErrorCode::kInconsistent, "SdoClient.busy"));
    EXPECT_TRUE(fails_with(client.start_download(0x1000, 0, v), ErrorCode::kInconsistent, "SdoClient.busy"));
}

}  // namespace
}  // namespace emask::protocol::canopen
