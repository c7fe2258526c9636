// pull_session against a scripted device holding one session's files: a
// whole pull, a resume from a .partial an interrupted run left, a file that
// is already complete, a table CRC mismatch, a session without metadata.json.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include <nlohmann/json.hpp>

#include "device/session_pull.hpp"
#include "emask/protocol/crc32.hpp"
#include "fake_endpoint.hpp"

namespace emask::host::device {
namespace {

using namespace std::chrono_literals;
using testing::FakeEndpoint;
using testing::reply_to;
namespace ph = protocol::hid;
namespace fs = std::filesystem;

using Bytes = std::vector<std::uint8_t>;

Bytes pattern(std::size_t n, int seed) {
    Bytes out(n);
    for (std::size_t i = 0; i < n; ++i)
        out[i] = static_cast<std::uint8_t>(i * 13 + static_cast<std::size_t>(seed));
    return out;
}

// One stored session (id 42) and what the client asked for.
struct SessionDevice {
    std::map<std::string, Bytes> files;  // as stored, incl. metadata.json when present
    ph::SessionEntry entry;
    std::vector<std::pair<std::string, std::uint32_t>> fetches;  // name, offset

    void serve(const ph::Command& cmd, FakeEndpoint& ep) {
        if (std::holds_alternative<ph::ListSessions>(cmd.args)) {
            ph::SessionList list;
            list.total_sessions = 1;
            list.count = 1;
            list.entries[0] = entry;
            ep.push(*ph::make_reply(cmd.request_id, ph::ResultCode::kOk, list, 0, 1));
            return;
        }
        const auto* fetch = std::get_if<ph::FetchBlob>(&cmd.args);
        if (fetch == nullptr) return;
        const std::string name(fetch->name.view());
        const auto it = files.find(name);
        if (fetch->session_id != entry.session_id || it == files.end()) {
            ep.push(reply_to(cmd, ph::ResultCode::kNotFound));
            return;
        }
        fetches.emplace_back(name, fetch->offset);
        const Bytes& blob = it->second;
        const auto id = static_cast<std::uint16_t>(fetches.size());
        const ph::FetchBlobReply info{id, static_cast<std::uint32_t>(blob.size()), protocol::crc32(blob)};
        ep.push(*ph::make_reply(cmd.request_id, ph::Opcode::kFetchBlob, ph::ResultCode::kOk, info));
        const std::size_t cap = ph::blob_data_capacity(ph::ReportSize::kFullSpeed);
        for (std::size_t off = fetch->offset; off < blob.size(); off += cap) {
            ph::BlobChunk c;
            c.blob_id = id;
            c.offset = static_cast<std::uint32_t>(off);
            c.length = static_cast<std::uint16_t>(std::min(cap, blob.size() - off));
            std::copy_n(blob.begin() + static_cast<std::ptrdiff_t>(off), c.length, c.data.begin());
            ep.push(c);
        }
    }
    std::size_t fetches_of(const std::string& name) const {
        std::size_t n = 0;
        for (const auto& f : fetches) n += f.first == name ? 1 : 0;
        return n;
    }
};

// A scan session as the daemon writes it: metadata.json's files table is an
// object keyed by name, {"bytes", "crc32"}.
SessionDevice scan_session(bool complete = true) {
    SessionDevice d;
    d.files["panorama.png"] = pattern(2500, 1);
    d.files["panorama_mask.png"] = pattern(700, 2);
    d.files["angles.csv"] = pattern(333, 3);
    nlohmann::json meta = {{"kind", "scan"}, {"complete", complete}};
    for (const auto& [name, bytes] : d.files)
        meta["files"][name] = {{"bytes", bytes.size()}, {"crc32", protocol::crc32(bytes)}};
    if (!complete) meta["incomplete_reason"] = "e-stop pressed";
    const std::string text = meta.dump(2);
    d.files["metadata.json"] = Bytes(text.begin(), text.end());
    d.entry.session_id = 42;
    d.entry.kind = ph::SessionKind::kScan;
    d.entry.complete = complete;
    d.entry.file_count = 4;
    return d;
}

struct Rig {
    explicit Rig(SessionDevice& dev) {
        auto ep = std::make_unique<FakeEndpoint>(
            [&dev](const ph::Command& c, FakeEndpoint& e) { dev.serve(c, e); });
        client = std::make_unique<DeviceClient>(DeviceClient::adopt(std::move(ep)));
        dir = fs::temp_directory_path() / ("emask-pull-" + std::to_string(::getpid()) + "-" +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir);
    }
    ~Rig() { fs::remove_all(dir); }
    std::unique_ptr<DeviceClient> client;
    fs::path dir;
};

Bytes read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void write(const fs::path& p, const Bytes& b) {
    std::ofstream out(p, std::ios::binary);
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

const PulledFile* find(const PullResult& r, const std::string& name) {
    for (const PulledFile& f : r.files)
        if (f.name == name) return &f;
    return nullptr;
}

TEST(SessionPull, PullsEveryFileVerifiedWithProgress) {
    SessionDevice dev = scan_session();
    Rig rig(dev);
    std::uint64_t last_all = 0;
    std::uint64_t all_total = 0;
    auto r = pull_session(
        *rig.client, 42, rig.dir.string(),
        [&](const std::string&, std::uint64_t, std::uint64_t, std::uint64_t all, std::uint64_t total) {
            EXPECT_GE(all, last_all);
            last_all = all;
            all_total = total;
        });
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_TRUE(r->complete);
    EXPECT_EQ(r->kind, "scan");
    EXPECT_EQ(r->incomplete_reason, "");
    EXPECT_EQ(r->files.size(), 4U);
    for (const auto& [name, bytes] : dev.files) {
        EXPECT_EQ(read(rig.dir / name), bytes) << name;
        EXPECT_FALSE(fs::exists(rig.dir / (name + ".partial"))) << name;
    }
    EXPECT_EQ(dev.fetches.front().first, "metadata.json");
    const std::uint64_t total = 2500 + 700 + 333 + dev.files["metadata.json"].size();
    EXPECT_EQ(all_total, total);
    EXPECT_EQ(last_all, total);
    ASSERT_NE(find(*r, "angles.csv"), nullptr);
    EXPECT_EQ(find(*r, "angles.csv")->crc32, protocol::crc32(dev.files["angles.csv"]));
    EXPECT_TRUE(find(*r, "angles.csv")->fetched);
}

TEST(SessionPull, ResumesFromAPartialAndSkipsWhatIsComplete) {
    SessionDevice dev = scan_session();
    Rig rig(dev);
    fs::create_directories(rig.dir);
    // An interrupted run left 1000 bytes of the panorama and the whole mask.
    const Bytes& pano = dev.files["panorama.png"];
    write(rig.dir / "panorama.png.partial", Bytes(pano.begin(), pano.begin() + 1000));
    write(rig.dir / "panorama_mask.png", dev.files["panorama_mask.png"]);
    auto r = pull_session(*rig.client, 42, rig.dir.string());
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(read(rig.dir / "panorama.png"), pano);
    EXPECT_FALSE(fs::exists(rig.dir / "panorama.png.partial"));
    EXPECT_EQ(dev.fetches_of("panorama_mask.png"), 0U);
    ASSERT_EQ(dev.fetches_of("panorama.png"), 1U);
    for (const auto& f : dev.fetches) {
        if (f.first == "panorama.png") {
            EXPECT_EQ(f.second, 1000U);
        }
    }
    ASSERT_NE(find(*r, "panorama.png"), nullptr);
    EXPECT_EQ(find(*r, "panorama.png")->resumed_from, 1000U);
    ASSERT_NE(find(*r, "panorama_mask.png"), nullptr);
    EXPECT_FALSE(find(*r, "panorama_mask.png")->fetched);
}

TEST(SessionPull, AStalePartialIsFetchedAgainFromZero) {
    SessionDevice dev = scan_session();
    Rig rig(dev);
    fs::create_directories(rig.dir);
    write(rig.dir / "angles.csv.partial", Bytes(100, 0xEE));  // not a prefix of the file
    auto r = pull_session(*rig.client, 42, rig.dir.string());
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(read(rig.dir / "angles.csv"), dev.files["angles.csv"]);
    EXPECT_EQ(dev.fetches_of("angles.csv"), 2U);  // at 100 (CRC mismatch), then at 0
    EXPECT_EQ(find(*r, "angles.csv")->resumed_from, 0U);
}

TEST(SessionPull, RefusesAFileThatDisagreesWithTheTable) {
    SessionDevice dev = scan_session();
    // The table says another CRC than the file the device sends (whose
    // transfer CRC is right): the pull must not accept it.
    nlohmann::json meta = nlohmann::json::parse(dev.files["metadata.json"]);
    meta["files"]["angles.csv"]["crc32"] = protocol::crc32(dev.files["angles.csv"]) ^ 0x55U;
    const std::string text = meta.dump();
    dev.files["metadata.json"] = Bytes(text.begin(), text.end());
    Rig rig(dev);
    auto r = pull_session(*rig.client, 42, rig.dir.string());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), StatusCode::kProtocol);
    EXPECT_NE(r.status().message().find("angles.csv"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find("metadata.json says"), std::string::npos) << r.status().message();
    EXPECT_FALSE(fs::exists(rig.dir / "angles.csv"));
    // The other files were still pulled: nothing that could be kept is lost.
    EXPECT_EQ(read(rig.dir / "panorama.png"), dev.files["panorama.png"]);
}

TEST(SessionPull, AnIncompleteSessionCarriesItsReason) {
    SessionDevice dev = scan_session(false);
    Rig rig(dev);
    auto r = pull_session(*rig.client, 42, rig.dir.string());
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_FALSE(r->complete);
    EXPECT_EQ(r->incomplete_reason, "e-stop pressed");
}

TEST(SessionPull, WithoutMetadataPullsTheKindsFilesByTransferCrc) {
    SessionDevice dev;
    dev.entry.session_id = 42;
    dev.entry.kind = ph::SessionKind::kTrack;
    dev.entry.complete = false;
    dev.files["tracks.csv"] = pattern(900, 5);
    Rig rig(dev);
    auto r = pull_session(*rig.client, 42, rig.dir.string());
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_FALSE(r->complete);
    EXPECT_EQ(r->kind, "track");
    EXPECT_NE(r->incomplete_reason.find("metadata.json"), std::string::npos);
    EXPECT_EQ(read(rig.dir / "tracks.csv"), dev.files["tracks.csv"]);
    EXPECT_FALSE(fs::exists(rig.dir / "metadata.json"));
}

TEST(SessionPull, AnUnknownSessionIsNotFound) {
    SessionDevice dev = scan_session();
    Rig rig(dev);
    auto r = pull_session(*rig.client, 7, rig.dir.string());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
    EXPECT_NE(r.status().message().find("session 7"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find("42"), std::string::npos) << r.status().message();
}

TEST(SessionPull, AMetadataWithoutATableIsRefused) {
    SessionDevice dev = scan_session();
    const std::string text = R"({"kind": "scan"})";
    dev.files["metadata.json"] = Bytes(text.begin(), text.end());
    Rig rig(dev);
    auto r = pull_session(*rig.client, 42, rig.dir.string());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), StatusCode::kProtocol);
    EXPECT_NE(r.status().message().find("no files table"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace emask::host::device
