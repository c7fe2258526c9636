// emask-hid-descriptor, run as a process: its bytes are the protocol's
// report_descriptor() and the hand-typed vector of docs/protocol.md §1.2.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "emask/protocol/hid/descriptor.hpp"

namespace {

namespace hid = emask::protocol::hid;

struct ToolRun {
    int exit_code = -1;
    std::vector<std::uint8_t> out;  // stdout
};

// Runs the tool with `args` (shell words), stdout captured, stderr to err_file.
ToolRun run_tool(const std::string& args, const std::string& err_file = "/dev/null") {
    const std::string cmd =
        std::string("'") + EMASK_HID_DESCRIPTOR_TOOL + "' " + args + " 2>'" + err_file + "'";
    ToolRun run;
    std::FILE* p = ::popen(cmd.c_str(), "r");
    if (p == nullptr) return run;
    std::array<std::uint8_t, 512> buf{};
    std::size_t n = 0;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0)
        run.out.insert(run.out.end(), buf.begin(), buf.begin() + static_cast<long>(n));
    const int status = ::pclose(p);
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return run;
}

std::vector<std::uint8_t> bytes_of(std::span<const std::uint8_t> s) { return {s.begin(), s.end()}; }

std::vector<std::uint8_t> read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string temp_path(const char* name) {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir != nullptr ? dir : "/tmp") + "/emask-hid-descriptor-test-" +
           std::to_string(::getpid()) + "-" + name;
}

TEST(HidDescriptorTool, StdoutIsTheProtocolDescriptor) {
    const ToolRun full = run_tool("--size 64");
    EXPECT_EQ(full.exit_code, 0);
    EXPECT_EQ(full.out, bytes_of(hid::report_descriptor(hid::ReportSize::kFullSpeed)));
    const ToolRun high = run_tool("--size 1024");
    EXPECT_EQ(high.exit_code, 0);
    EXPECT_EQ(high.out, bytes_of(hid::report_descriptor(hid::ReportSize::kHighSpeed)));
}

TEST(HidDescriptorTool, MatchesTheDocumentedBytes) {
    // docs/protocol.md §1.2, by hand.
    const std::vector<std::uint8_t> doc64{0x06, 0x00, 0xFF, 0x09, 0x01, 0xA1, 0x01, 0x15, 0x00, 0x26, 0xFF,
                                          0x00, 0x75, 0x08, 0x85, 0x01, 0x09, 0x11, 0x95, 0x3F, 0x81, 0x02,
                                          0x85, 0x02, 0x09, 0x12, 0x95, 0x3F, 0x81, 0x02, 0x85, 0x03, 0x09,
                                          0x13, 0x95, 0x3F, 0x81, 0x02, 0x85, 0x04, 0x09, 0x14, 0x95, 0x3F,
                                          0x81, 0x02, 0x85, 0x10, 0x09, 0x20, 0x95, 0x3F, 0x91, 0x02, 0xC0};
    EXPECT_EQ(run_tool("--size 64").out, doc64);
    const ToolRun high = run_tool("--size 1024");
    ASSERT_EQ(high.out.size(), 60U);
    // Report Count 1023 (96 FF 03) for the first report, where 64 has 95 3F.
    EXPECT_EQ(high.out[18], 0x96);
    EXPECT_EQ(high.out[19], 0xFF);
    EXPECT_EQ(high.out[20], 0x03);
    EXPECT_EQ(high.out.back(), 0xC0);
}

TEST(HidDescriptorTool, WritesTheFileGivenWithOut) {
    const std::string file = temp_path("out.bin");
    const ToolRun run = run_tool("--size 1024 --out '" + file + "'");
    EXPECT_EQ(run.exit_code, 0);
    EXPECT_TRUE(run.out.empty());
    EXPECT_EQ(read_file(file), bytes_of(hid::report_descriptor(hid::ReportSize::kHighSpeed)));
    std::remove(file.c_str());
}

TEST(HidDescriptorTool, RefusesOtherSizesAndWritesNothing) {
    const std::string err = temp_path("err.txt");
    for (const char* args : {"--size 65", "--size 0", "--size 512", "--size abc", "", "--size"}) {
        const ToolRun run = run_tool(args, err);
        EXPECT_NE(run.exit_code, 0) << args;
        EXPECT_TRUE(run.out.empty()) << args;
    }
    run_tool("--size 100", err);
    EXPECT_NE(read_text(err).find("--size"), std::string::npos) << read_text(err);
    std::remove(err.c_str());
}

TEST(HidDescriptorTool, UnwritableOutputFailsWithTheFileName) {
    const std::string err = temp_path("err2.txt");
    const ToolRun run = run_tool("--size 64 --out /nonexistent-dir/x.bin", err);
    EXPECT_EQ(run.exit_code, 1);
    EXPECT_NE(read_text(err).find("cannot write /nonexistent-dir/x.bin"), std::string::npos)
        << read_text(err);
    std::remove(err.c_str());
}

}  // namespace
