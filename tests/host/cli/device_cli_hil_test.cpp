// The device commands against the simulated appliance (emask-sim + the real
// emaskd, tests/firmware/daemon/support), run as the real `emask` binary.
// One appliance for the whole sequence: booting one costs ~2 s and the scan
// ~11 s, so the steps share it and run in order.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "appliance.hpp"
#include "emask/protocol/crc32.hpp"
#include "run_emask.hpp"

namespace emask::host::cli::testing {
namespace {

namespace fs = std::filesystem;
using emask::firmware::daemon::testing::Appliance;
using namespace std::chrono_literals;

nlohmann::json parse(const std::string& text) { return nlohmann::json::parse(text, nullptr, false); }

std::vector<std::uint8_t> read_bytes(const fs::path& path) {
    const std::string text = read_text(path.string());
    return {text.begin(), text.end()};
}

// Every file metadata.json's table names is in `dir` with that size and
// CRC-32, and no .partial is left. Returns the number of files checked.
std::size_t expect_files_match_metadata(const fs::path& dir) {
    const nlohmann::json meta = parse(read_text((dir / "metadata.json").string()));
    EXPECT_FALSE(meta.is_discarded()) << dir / "metadata.json";
    if (meta.is_discarded() || !meta.contains("files")) {
        ADD_FAILURE() << "no files table in " << dir / "metadata.json";
        return 0;
    }
    std::size_t checked = 0;
    auto check = [&](const std::string& name, std::uint64_t size, std::uint64_t crc) {
        if (name == "metadata.json") return;  // cannot hold its own checksum
        const std::vector<std::uint8_t> bytes = read_bytes(dir / name);
        EXPECT_EQ(bytes.size(), size) << name;
        EXPECT_EQ(protocol::crc32(bytes), crc) << name;
        ++checked;
    };
    const nlohmann::json& files = meta["files"];
    if (files.is_object()) {
        for (const auto& item : files.items())
            check(item.key(), item.value().value("bytes", std::uint64_t{0}),
                  item.value().value("crc32", std::uint64_t{0}));
    } else {
        for (const nlohmann::json& f : files)
            check(f.value("name", ""), f.value("size_bytes", std::uint64_t{0}),
                  f.value("crc32", std::uint64_t{0}));
    }
    for (const fs::directory_entry& e : fs::directory_iterator(dir))
        EXPECT_NE(e.path().extension(), ".partial") << e.path();
    return checked;
}

std::size_t count_lines(const std::string& text) {
    return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

class DeviceCliHil : public ::testing::Test {
protected:
    void SetUp() override {
        auto app = Appliance::start({});
        ASSERT_TRUE(app) << app.status().message();
        app_ = std::move(*app);
        app_->client.reset();  // the link takes one host: from here the CLI is it
        env_.vars["EMASK_SIM_DIR"] = app_->sim.dir();
        env_.vars["EMASK_DEVICE"] = std::nullopt;
        socket_ = app_->sim.endpoint("hid");
        work_ = make_temp_dir("hil");
    }
    void TearDown() override {
        if (HasFailure() && app_) std::cerr << app_->diagnostics() << "\n";
        app_.reset();
        std::error_code ec;
        fs::remove_all(work_, ec);
    }
    EmaskResult run(const std::vector<std::string>& args, std::chrono::milliseconds timeout = 60s) {
        return run_emask(args, env_, timeout);
    }

    std::unique_ptr<Appliance> app_;
    EmaskEnv env_;
    std::string socket_;
    std::string work_;
};

TEST_F(DeviceCliHil, ScanPullResumeListDeleteAndInterrupt) {
    // devices: the simulated appliance, found through $EMASK_SIM_DIR.
    ASSERT_EQ(socket_, app_->sim.dir() + "/hid.sock");
    const EmaskResult devices = run({"devices"});
    ASSERT_EQ(devices.exit_code, 0) << devices.err;
    EXPECT_NE(devices.out.find("hidsock:" + socket_), std::string::npos) << devices.out;
    EXPECT_NE(devices.out.find("  sim  "), std::string::npos) << devices.out;
    const EmaskResult devices_json = run({"devices", "--json"});
    ASSERT_EQ(devices_json.exit_code, 0) << devices_json.err;
    const nlohmann::json dj = parse(devices_json.out);
    ASSERT_TRUE(dj.is_array() && dj.size() == 1) << devices_json.out;
    EXPECT_EQ(dj[0]["url"], "hidsock:" + socket_);
    EXPECT_EQ(dj[0]["transport"], "sim");
    EXPECT_EQ(dj[0]["path"], socket_);
    for (const char* key : {"serial", "product"}) EXPECT_TRUE(dj[0].contains(key)) << key;

    // status: idle, the simulated board.
    const EmaskResult status = run({"status"});
    ASSERT_EQ(status.exit_code, 0) << status.err;
    EXPECT_NE(status.out.find("state        idle"), std::string::npos) << status.out;
    EXPECT_NE(status.out.find("board        sim"), std::string::npos) << status.out;
    const EmaskResult status_json = run({"status", "--json", "--device", "hidsock:" + socket_});
    ASSERT_EQ(status_json.exit_code, 0) << status_json.err;
    const nlohmann::json sj = parse(status_json.out);
    ASSERT_TRUE(sj.is_object()) << status_json.out;
    EXPECT_EQ(sj["state"], "idle");
    EXPECT_EQ(sj["fault_bits"], 0);
    EXPECT_EQ(sj["faults"], nlohmann::json::array());
    EXPECT_EQ(sj["board"], "sim");
    EXPECT_EQ(sj["report_size"], 1024);
    EXPECT_GE(sj["protocol_version"].get<int>(), 1);
    EXPECT_GT(sj["timestamp_us"].get<std::uint64_t>(), 0U);
    EXPECT_FALSE(sj["firmware_version"].get<std::string>().empty());

    // status --watch: a line at least once a second until Ctrl-C, exit 0.
    {
        EmaskProcess watch({"status", "--watch", "--json"}, env_);
        std::this_thread::sleep_for(2500ms);
        watch.signal(SIGINT);
        const EmaskResult w = watch.wait(5s);
        EXPECT_EQ(w.exit_code, 0) << w.err;
        const std::size_t lines = count_lines(w.out);
        EXPECT_GE(lines, 2U) << w.out;   // the first, then ≥ 1 Hz for 2.5 s (minus the connect)
        EXPECT_LE(lines, 10U) << w.out;  // idle does not change: no line per Status (20 Hz)
        std::istringstream in(w.out);
        for (std::string line; std::getline(in, line);) EXPECT_EQ(parse(line)["state"], "idle") << line;
    }

    // stop and clear-fault in idle: fine, and they say where it is.
    const EmaskResult stop = run({"stop"});
    EXPECT_EQ(stop.exit_code, 0) << stop.err;
    EXPECT_EQ(stop.out, "stopped: the appliance is idle\n");
    const EmaskResult clear = run({"clear-fault", "--all"});
    EXPECT_EQ(clear.exit_code, 0) << clear.err;
    EXPECT_EQ(clear.out, "no fault latched; the appliance is idle\n");

    // scan: progress on stderr (not a tty: a line per 10 %), the session pulled.
    const fs::path scan_dir = fs::path(work_) / "scan";
    const EmaskResult scan = run({"scan", "--out", scan_dir.string(), "--speed", "60", "--json"}, 120s);
    ASSERT_EQ(scan.exit_code, 0) << scan.err;
    EXPECT_NE(scan.err.find("scan: 10 % ("), std::string::npos) << scan.err;
    EXPECT_NE(scan.err.find("scan: 50 % ("), std::string::npos) << scan.err;
    EXPECT_NE(scan.err.find("scan: 90 % ("), std::string::npos) << scan.err;
    EXPECT_NE(scan.err.find("pull session "), std::string::npos) << scan.err;
    const nlohmann::json pulled = parse(scan.out);
    ASSERT_TRUE(pulled.is_object()) << scan.out;
    EXPECT_EQ(pulled["complete"], true);
    EXPECT_EQ(pulled["kind"], "scan");
    const auto session = pulled["session_id"].get<std::uint32_t>();
    ASSERT_GT(session, 0U);
    for (const char* name : {"panorama.png", "panorama_mask.png", "angles.csv", "metadata.json"})
        EXPECT_TRUE(fs::is_regular_file(scan_dir / name)) << name;
    EXPECT_GE(expect_files_match_metadata(scan_dir), 3U);

    // sessions list: the scan, complete, with its files' bytes.
    const EmaskResult list = run({"sessions", "list", "--json"});
    ASSERT_EQ(list.exit_code, 0) << list.err;
    const nlohmann::json lj = parse(list.out);
    ASSERT_TRUE(lj.is_array()) << list.out;
    const nlohmann::json* entry = nullptr;
    for (const nlohmann::json& e : lj)
        if (e["session_id"] == session) entry = &e;
    ASSERT_NE(entry, nullptr) << list.out;
    EXPECT_EQ((*entry)["kind"], "scan");
    EXPECT_EQ((*entry)["complete"], true);
    EXPECT_EQ((*entry)["file_count"].get<std::size_t>(), pulled["files"].size());
    std::uint64_t on_disk = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(scan_dir)) on_disk += fs::file_size(e.path());
    EXPECT_EQ((*entry)["total_bytes"].get<std::uint64_t>(), on_disk);
    EXPECT_EQ((*entry)["created"].get<std::string>().size(), 20U);  // 2026-12-14T06:30:12Z
    const EmaskResult list_text = run({"sessions", "list"});
    ASSERT_EQ(list_text.exit_code, 0) << list_text.err;
    EXPECT_NE(list_text.out.find(std::to_string(session) + " "), std::string::npos) << list_text.out;
    EXPECT_NE(list_text.out.find("complete"), std::string::npos) << list_text.out;

    // sessions pull resumes a truncated .partial and ends byte-identical.
    const fs::path again = fs::path(work_) / "again";
    fs::create_directories(again);
    const std::vector<std::uint8_t> pano = read_bytes(scan_dir / "panorama.png");
    ASSERT_GT(pano.size(), 1000U);
    const std::size_t half = pano.size() / 2;
    {
        std::ofstream partial(again / "panorama.png.partial", std::ios::binary);
        partial.write(reinterpret_cast<const char*>(pano.data()), static_cast<std::streamsize>(half));
    }
    const EmaskResult pull =
        run({"sessions", "pull", std::to_string(session), "--out", again.string(), "--json"});
    ASSERT_EQ(pull.exit_code, 0) << pull.err;
    const nlohmann::json pj = parse(pull.out);
    ASSERT_TRUE(pj.is_object()) << pull.out;
    bool saw_resume = false;
    for (const nlohmann::json& f : pj["files"])
        if (f["name"] == "panorama.png") {
            EXPECT_EQ(f["resumed_from"].get<std::size_t>(), half);
            saw_resume = true;
        }
    EXPECT_TRUE(saw_resume) << pull.out;
    EXPECT_EQ(read_bytes(again / "panorama.png"), pano);
    expect_files_match_metadata(again);

    // Pulling the same folder again fetches no data file again (metadata.json
    // is always read: it is the table the others are checked against).
    const EmaskResult repeat =
        run({"sessions", "pull", std::to_string(session), "--out", again.string(), "--json"});
    ASSERT_EQ(repeat.exit_code, 0) << repeat.err;
    const nlohmann::json rj = parse(repeat.out);
    ASSERT_TRUE(rj.is_object()) << repeat.out;
    EXPECT_EQ(rj["files"].size(), pj["files"].size());
    for (const nlohmann::json& f : rj["files"]) {
        if (f["name"] != "metadata.json") {
            EXPECT_EQ(f["fetched"], false) << f.dump();
        }
    }

    // --all: each session into DIR/<10-digit id>/.
    const fs::path all = fs::path(work_) / "all";
    const EmaskResult pull_all = run({"sessions", "pull", "--all", "--out", all.string()});
    ASSERT_EQ(pull_all.exit_code, 0) << pull_all.err;
    char ten[16];
    std::snprintf(ten, sizeof ten, "%010u", session);
    expect_files_match_metadata(all / ten);

    // Ctrl-C mid-scan: stop sent, the partial session pulled, exit 4.
    const fs::path cut = fs::path(work_) / "cut";
    {
        EmaskProcess scan2({"scan", "--out", cut.string(), "--speed", "40", "--no-home"}, env_);
        const auto end = std::chrono::steady_clock::now() + 30s;
        while (scan2.err_so_far().find("scan: 20 %") == std::string::npos &&
               std::chrono::steady_clock::now() < end)
            std::this_thread::sleep_for(50ms);
        ASSERT_NE(scan2.err_so_far().find("scan: 20 %"), std::string::npos) << scan2.err_so_far();
        scan2.signal(SIGINT);
        const EmaskResult r = scan2.wait(60s);
        EXPECT_EQ(r.exit_code, 4) << r.err;
        EXPECT_NE(r.err.find("interrupted (Ctrl-C): sending stop"), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("incomplete"), std::string::npos) << r.err;
        EXPECT_NE(r.out.find("incomplete"), std::string::npos) << r.out;
        const nlohmann::json meta = parse(read_text((cut / "metadata.json").string()));
        EXPECT_EQ(meta.value("complete", true), false);
        expect_files_match_metadata(cut);
    }
    const EmaskResult after = run({"status", "--json"});
    EXPECT_EQ(parse(after.out)["state"], "idle") << after.out << after.err;

    // delete: gone from the list; deleting it again is the device's not-found.
    const EmaskResult del = run({"sessions", "delete", std::to_string(session)});
    ASSERT_EQ(del.exit_code, 0) << del.err;
    EXPECT_EQ(del.out, "deleted session " + std::to_string(session) + "\n");
    const nlohmann::json left = parse(run({"sessions", "list", "--json"}).out);
    ASSERT_TRUE(left.is_array());
    for (const nlohmann::json& e : left) EXPECT_NE(e["session_id"], session);
    const EmaskResult del_again = run({"sessions", "delete", std::to_string(session)});
    EXPECT_EQ(del_again.exit_code, 3) << del_again.err;
    EXPECT_NE(del_again.err.find("not-found"), std::string::npos) << del_again.err;
}

}  // namespace
}  // namespace emask::host::cli::testing
