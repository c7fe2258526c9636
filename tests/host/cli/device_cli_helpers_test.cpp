// The device commands' helpers alone: the progress display in both modes,
// the JSON and text forms, and the option parsers' bounds.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "cli/device_json.hpp"
#include "cli/device_options.hpp"
#include "cli/device_progress.hpp"

namespace emask::host::cli {
namespace {

namespace ph = protocol::hid;

std::size_t count_of(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

TEST(ProgressBar, WithoutATerminalPrintsOneLinePerTenPercent) {
    std::ostringstream out;
    {
        ProgressBar bar(out, "scan", ProgressUnit::kCount, false, "columns");
        for (std::uint64_t done = 0; done <= 2048; done += 16)
            bar.update(done, 2048, 1'000'000 + done * 1000);
    }
    const std::string text = out.str();
    EXPECT_EQ(count_of(text, "\n"), 10U) << text;
    EXPECT_EQ(text.find('\r'), std::string::npos);
    EXPECT_NE(text.find("scan: 10 % ("), std::string::npos) << text;
    EXPECT_NE(text.find("scan: 100 % (2048 columns of 2048 columns"), std::string::npos) << text;
    // 16 columns per 16 ms: 1000 columns/s.
    EXPECT_NE(text.find("1000 columns/s"), std::string::npos) << text;
    EXPECT_NE(text.find("ETA 1 s"), std::string::npos) << text;
}

TEST(ProgressBar, OnATerminalRedrawsOneLineAtMostTenTimesASecond) {
    std::ostringstream out;
    {
        ProgressBar bar(out, "pull", ProgressUnit::kBytes, true);
        // 1 MiB over 1 s in 1000 updates: about 10 redraws plus the last one.
        for (std::uint64_t i = 0; i <= 1000; ++i) bar.update(i * 1048, 1048 * 1000, i * 1000);
    }
    const std::string text = out.str();
    const std::size_t redraws = count_of(text, "\r");
    EXPECT_GE(redraws, 10U) << text;
    EXPECT_LE(redraws, 13U) << text;
    EXPECT_EQ(count_of(text, "\n"), 1U);  // finish() ends the line
    EXPECT_NE(text.find("100.0 %"), std::string::npos);
    EXPECT_NE(text.find("MiB/s"), std::string::npos);
    EXPECT_NE(text.find("[##############################]"), std::string::npos);
}

TEST(ProgressBar, ATotalOfZeroPrintsNothing) {
    std::ostringstream out;
    {
        ProgressBar bar(out, "pull", ProgressUnit::kBytes, false);
        bar.update(0, 0, 0);
    }
    EXPECT_TRUE(out.str().empty());
}

TEST(DeviceJson, StatusHasEveryFieldOfTheSpecification) {
    ph::Status s;
    s.state = ph::DaemonState::kScanning;
    s.progress_permille = 420;
    s.fault_bits = ph::fault::kEstop | ph::fault::kDriveHeartbeat;
    s.session_id = 7;
    s.frame_count = 100;
    s.dropped_frame_count = 2;
    s.undelivered_report_count = 3;
    s.timestamp_us = 123456;
    ph::InfoReply info;
    info.firmware_version = *ph::InfoText::from("0.1.0");
    info.board_name = *ph::InfoText::from("sim");
    info.report_size = ph::ReportSize::kHighSpeed;
    const nlohmann::json j = status_json(s, info);
    for (const char* key : {"state", "progress_permille", "fault_bits", "faults", "session_id", "frame_count",
                            "dropped_frame_count", "undelivered_report_count", "timestamp_us",
                            "firmware_version", "board", "report_size", "protocol_version"})
        EXPECT_TRUE(j.contains(key)) << key;
    EXPECT_EQ(j.size(), 13U);
    EXPECT_EQ(j["state"], "scanning");
    EXPECT_EQ(j["faults"], nlohmann::json({"estop", "drive_heartbeat"}));
    EXPECT_EQ(j["fault_bits"], 5);
    EXPECT_EQ(j["report_size"], 1024);
    EXPECT_EQ(j["board"], "sim");
    EXPECT_EQ(j["timestamp_us"], 123456);
    EXPECT_TRUE(status_json(s, std::nullopt)["board"].is_null());
}

TEST(DeviceJson, SessionsAndTheirTimesAndFolders) {
    ph::SessionEntry e;
    e.session_id = 42;
    e.kind = ph::SessionKind::kTrack;
    e.complete = false;
    e.created_unix_us = 1'765'693'812'500'000ULL;  // 2025-12-14T06:30:12.5Z
    e.total_bytes = 999;
    e.file_count = 2;
    const nlohmann::json j = session_json(e);
    EXPECT_EQ(j["session_id"], 42);
    EXPECT_EQ(j["kind"], "track");
    EXPECT_EQ(j["complete"], false);
    EXPECT_EQ(j["created"], "2025-12-14T06:30:12Z");
    EXPECT_EQ(j["created_unix_us"], 1'765'693'812'500'000ULL);
    EXPECT_EQ(j["total_bytes"], 999);
    EXPECT_EQ(j["file_count"], 2);
    EXPECT_EQ(iso8601_utc(0), "1970-01-01T00:00:00Z");
    EXPECT_EQ(session_dir_name(42), "0000000042");
    EXPECT_EQ(session_dir_name(4294967295U), "4294967295");
    EXPECT_EQ(fault_list(0), std::vector<std::string>{});
    EXPECT_EQ(fault_list(1U << 31), std::vector<std::string>{"bit31"});
}

TEST(DeviceOptions, NumbersOutsideTheirRangeAreUsageErrors) {
    EXPECT_EQ(parse_unsigned("--columns", "1", 1, 65535), 1U);
    EXPECT_EQ(parse_unsigned("--columns", "65535", 1, 65535), 65535U);
    EXPECT_EQ(parse_unsigned("--mask", "0x5", 1, 0xFFF), 5U);
    for (const char* bad : {"0", "65536", "", "-1", "+3", " 3", "3 ", "1e3", "abc"}) {
        try {
            (void)parse_unsigned("--columns", bad, 1, 65535);
            ADD_FAILURE() << "accepted '" << bad << "'";
        } catch (const CommandFailure& f) {
            EXPECT_EQ(f.code(), kExitUsage);
            EXPECT_NE(std::string(f.what()).find("--columns"), std::string::npos) << f.what();
        }
    }
    EXPECT_DOUBLE_EQ(parse_positive("--speed", "36", 3600), 36.0);
    EXPECT_DOUBLE_EQ(parse_positive("--speed", "3600", 3600), 3600.0);
    for (const char* bad : {"0", "-1", "3600.5", "nan", "inf", "", "1x"})
        EXPECT_THROW((void)parse_positive("--speed", bad, 3600), CommandFailure) << bad;
}

TEST(DeviceOptions, RefusalsAndLinkErrorsHaveTheirExitCodes) {
    using drivers::StatusCode;
    EXPECT_EQ(exit_code_for({StatusCode::kUnsupported, "fault-active"}), kExitRefused);
    EXPECT_EQ(exit_code_for({StatusCode::kNotFound, "not-found"}), kExitRefused);
    EXPECT_EQ(exit_code_for({StatusCode::kBusy, "busy"}), kExitRefused);
    EXPECT_EQ(exit_code_for({StatusCode::kTimeout, "no reply"}), kExitDevice);
    EXPECT_EQ(exit_code_for({StatusCode::kDisconnected, "gone"}), kExitDevice);
    EXPECT_EQ(exit_code_for({StatusCode::kProtocol, "crc"}), kExitDevice);
    EXPECT_EQ(exit_code_for({StatusCode::kIo, "disk"}), kExitDevice);
}

}  // namespace
}  // namespace emask::host::cli
