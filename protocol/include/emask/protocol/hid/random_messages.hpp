// Random valid messages for property tests and `emask protocol selftest`.
// Values are drawn with a bias towards the bounds of every field. The
// sequence for a seed is the same on every platform (no std distributions).
#pragma once

#include <cstdint>
#include <random>

#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/command.hpp"
#include "emask/protocol/hid/reply.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"
#include "emask/protocol/hid/status.hpp"

namespace emask::protocol::hid {

class RandomMessages {
public:
    explicit RandomMessages(std::uint32_t seed) : rng_(seed) {}

    // Uniform in [lo, hi] (lo <= hi).
    std::uint64_t uniform(std::uint64_t lo, std::uint64_t hi);
    // lo or hi with probability 1/8 each, else uniform.
    std::uint64_t edgy(std::uint64_t lo, std::uint64_t hi);

    SpotRecord spot_record();
    CentroidFrame centroid_frame(ReportSize size);
    Status status();
    Reply reply(ReportSize size);  // raw payload bytes
    BlobChunk blob_chunk(ReportSize size);
    Command command(ReportSize size);  // every opcode equally likely
    Command command(ReportSize size, Opcode opcode);
    InfoReply info_reply();
    SessionList session_list(ReportSize size);
    FetchBlobReply fetch_blob_reply();

private:
    std::int32_t coordinate();
    std::mt19937 rng_;
};

}  // namespace emask::protocol::hid
