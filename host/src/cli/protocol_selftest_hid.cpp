// `emask protocol selftest`, HID part: randomized round trips of every report
// type at both report sizes, malformed variants that must be refused with
// the right error, and random corruptions that must be refused or re-encode
// to the very same bytes.
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "cli/protocol_selftest.hpp"
#include "emask/protocol/hid/hid.hpp"
#include "emask/protocol/hid/random_messages.hpp"

namespace emask::host {
namespace {

namespace hid = protocol::hid;
using protocol::ByteSpan;
using protocol::ErrorCode;
using protocol::MutableByteSpan;
using Bytes = std::vector<std::uint8_t>;

struct Counts {
    std::size_t round_tripped = 0;
    std::size_t malformed_refused = 0;
    std::size_t mutants_refused = 0;
    std::size_t mutants_canonical = 0;
};

// A variant of a valid encoding and the error it must be refused with.
struct Malformed {
    const char* what;
    Bytes bytes;
    ErrorCode expected;
};

// The Report ID after `id` in kReportSpecs: defined, but not this type's.
std::uint8_t other_report_id(std::uint8_t id) {
    for (std::size_t i = 0; i < hid::kReportSpecs.size(); ++i) {
        if (static_cast<std::uint8_t>(hid::kReportSpecs[i].id) == id) {
            return static_cast<std::uint8_t>(hid::kReportSpecs[(i + 1) % hid::kReportSpecs.size()].id);
        }
    }
    return 0;
}

// `corrupt` breaks one field in a way the decoder must refuse with
// `corrupt_code` whatever the message holds.
template <typename T, typename Make, typename Decode, typename Corrupt>
void check_report_type(const char* name, const SelftestOptions& options, hid::RandomMessages& rnd,
                       std::mt19937& mutate, Make make, Decode decode, Corrupt corrupt,
                       ErrorCode corrupt_code, Counts& counts, SelftestResult& result) {
    for (hid::ReportSize size : hid::kReportSizes) {
        const std::size_t n = hid::report_bytes(size);
        const std::string where = std::string(name) + " (" + std::to_string(n) + " B)";
        for (std::size_t i = 0; i < options.iterations; ++i) {
            const T value = make(rnd, size);
            Bytes bytes(n);
            auto written = encode(value, MutableByteSpan(bytes));
            if (!written.ok()) {
                result.fail(where + " #" + std::to_string(i) +
                            ": encode refused a valid message: " + written.error().message());
                continue;
            }
            auto decoded = decode(ByteSpan(bytes));
            if (!decoded.ok()) {
                result.fail(where + " #" + std::to_string(i) +
                            ": decode refused its own encoding: " + decoded.error().message());
                continue;
            }
            Bytes again(n);
            if (!(*decoded == value) || !encode(*decoded, MutableByteSpan(again)).ok() || again != bytes) {
                result.fail(where + " #" + std::to_string(i) + ": round trip changed the message");
                continue;
            }
            ++counts.round_tripped;

            std::vector<Malformed> variants;
            variants.push_back({"truncated", Bytes(bytes.begin(), bytes.end() - 1), ErrorCode::kWrongLength});
            Bytes longer = bytes;
            longer.push_back(0);
            variants.push_back({"extended", longer, ErrorCode::kWrongLength});
            Bytes other = bytes;
            other[0] = other_report_id(bytes[0]);
            variants.push_back({"other report id", other, ErrorCode::kUnknownReport});
            Bytes broken = bytes;
            corrupt(broken);
            variants.push_back({"corrupted field", broken, corrupt_code});
            for (const Malformed& m : variants) {
                auto d = decode(ByteSpan(m.bytes));
                if (d.ok()) {
                    result.fail(where + " #" + std::to_string(i) + ": " + m.what + " variant was accepted");
                } else if (d.error().code != m.expected) {
                    result.fail(where + " #" + std::to_string(i) + ": " + m.what + " variant refused as " +
                                d.error().message() + ", expected " + protocol::to_string(m.expected));
                } else {
                    ++counts.malformed_refused;
                }
            }

            // One random byte changed: refused, or accepted only if canonical.
            Bytes mutant = bytes;
            const std::size_t at = mutate() % n;
            mutant[at] = static_cast<std::uint8_t>(mutant[at] ^ (1U + mutate() % 255U));
            auto dm = decode(ByteSpan(mutant));
            if (!dm.ok()) {
                ++counts.mutants_refused;
                continue;
            }
            Bytes re(n);
            if (!encode(*dm, MutableByteSpan(re)).ok() || re != mutant) {
                result.fail(where + " #" + std::to_string(i) + ": corrupted byte " + std::to_string(at) +
                            " accepted but does not re-encode to the same bytes");
            } else {
                ++counts.mutants_canonical;
            }
        }
    }
}

template <typename P, typename Make, typename Decode>
void check_payload_type(const char* name, const SelftestOptions& options, hid::RandomMessages& rnd, Make make,
                        Decode decode, Counts& counts, SelftestResult& result) {
    for (hid::ReportSize size : hid::kReportSizes) {
        const std::string where = std::string(name) + " (" + std::to_string(hid::report_bytes(size)) + " B)";
        for (std::size_t i = 0; i < options.iterations; ++i) {
            const P value = make(rnd, size);
            Bytes payload(hid::reply_payload_capacity(size));
            auto n = encode(value, MutableByteSpan(payload));
            if (!n.ok()) {
                result.fail(where + " #" + std::to_string(i) + ": encode refused: " + n.error().message());
                continue;
            }
            payload.resize(*n);
            auto d = decode(ByteSpan(payload));
            Bytes again(*n);
            if (!d.ok() || !(*d == value) || !encode(*d, MutableByteSpan(again)).ok() || again != payload) {
                result.fail(where + " #" + std::to_string(i) + ": round trip failed");
                continue;
            }
            ++counts.round_tripped;
            Bytes longer = payload;
            longer.push_back(0);
            for (const Bytes& bad : {Bytes(payload.begin(), payload.end() - 1), longer}) {
                if (decode(ByteSpan(bad)).ok()) {
                    result.fail(where + " #" + std::to_string(i) + ": payload of the wrong length accepted");
                } else {
                    ++counts.malformed_refused;
                }
            }
        }
    }
}

}  // namespace

SelftestResult selftest_hid(const SelftestOptions& options) {
    SelftestResult result;
    result.format = "HID";
    hid::RandomMessages rnd(options.seed);
    std::mt19937 mutate(options.seed ^ 0x9E3779B9U);

    Counts reports;
    std::size_t types = 0;  // report types checked

    check_report_type<hid::CentroidFrame>(
        "CentroidFrame", options, rnd, mutate,
        [](hid::RandomMessages& r, hid::ReportSize s) { return r.centroid_frame(s); },
        hid::decode_centroid_frame, [](Bytes& b) { b[2] = 0; },  // part_count 0
        ErrorCode::kFieldOutOfRange, reports, result);
    ++types;
    check_report_type<hid::Status>(
        "Status", options, rnd, mutate, [](hid::RandomMessages& r, hid::ReportSize) { return r.status(); },
        hid::decode_status, [](Bytes& b) { b[1] = 0xFF; },  // state
        ErrorCode::kFieldOutOfRange, reports, result);
    ++types;
    check_report_type<hid::Reply>(
        "Reply", options, rnd, mutate, [](hid::RandomMessages& r, hid::ReportSize s) { return r.reply(s); },
        hid::decode_reply, [](Bytes& b) { b[4] = 0xFF; },  // result code
        ErrorCode::kFieldOutOfRange, reports, result);
    ++types;
    check_report_type<hid::BlobChunk>(
        "BlobChunk", options, rnd, mutate,
        [](hid::RandomMessages& r, hid::ReportSize s) { return r.blob_chunk(s); }, hid::decode_blob_chunk,
        [](Bytes& b) { b[7] = 0xFF, b[8] = 0xFF; },  // length beyond capacity
        ErrorCode::kInconsistent, reports, result);
    ++types;
    check_report_type<hid::Command>(
        "Command", options, rnd, mutate,
        [](hid::RandomMessages& r, hid::ReportSize s) { return r.command(s); }, hid::decode_command,
        [](Bytes& b) { b[3] = 0x00; },  // opcode 0 is never valid
        ErrorCode::kUnknownOpcode, reports, result);
    ++types;

    result.summary.push_back(std::to_string(types) + " report types x " +
                             std::to_string(hid::kReportSizes.size()) + " sizes, " +
                             std::to_string(reports.round_tripped) + " messages round-tripped, " +
                             std::to_string(reports.malformed_refused) + " malformed variants refused");
    result.summary.push_back(std::to_string(reports.mutants_refused + reports.mutants_canonical) +
                             " single-byte corruptions: " + std::to_string(reports.mutants_refused) +
                             " refused, " + std::to_string(reports.mutants_canonical) +
                             " still valid and re-encoded exactly");

    Counts payloads;
    check_payload_type<hid::InfoReply>(
        "InfoReply", options, rnd, [](hid::RandomMessages& r, hid::ReportSize) { return r.info_reply(); },
        hid::decode_info_reply, payloads, result);
    check_payload_type<hid::SessionList>(
        "SessionList", options, rnd,
        [](hid::RandomMessages& r, hid::ReportSize s) { return r.session_list(s); }, hid::decode_session_list,
        payloads, result);
    check_payload_type<hid::FetchBlobReply>(
        "FetchBlobReply", options, rnd,
        [](hid::RandomMessages& r, hid::ReportSize) { return r.fetch_blob_reply(); },
        hid::decode_fetch_blob_reply, payloads, result);
    result.summary.push_back("3 reply payload types x " + std::to_string(hid::kReportSizes.size()) +
                             " sizes, " + std::to_string(payloads.round_tripped) +
                             " payloads round-tripped, " + std::to_string(payloads.malformed_refused) +
                             " wrong-length variants refused");
    return result;
}

}  // namespace emask::host
