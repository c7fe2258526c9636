// `emask protocol ...`: inspect the wire contract compiled into this binary.
//
//   descriptor [--size 64|1024] [--format hex|c|bin]   the HID report descriptor
//   capacity [--spots N]...                            spots per report, frame rates
//   selftest [--iterations N] [--seed S]               randomized round trips
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/protocol_selftest.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "emask/protocol/hid/descriptor.hpp"
#include "emask/protocol/hid/report.hpp"

namespace emask::host {

namespace {

namespace hid = protocol::hid;

// CANopen and Modbus add their entries here.
constexpr std::array kFormatSelftests{
    FormatSelftest{"hid", &selftest_hid},
};

std::string hex_byte(std::uint8_t b, bool c_style) {
    char text[8];
    std::snprintf(text, sizeof text, c_style ? "0x%02X" : "%02X", b);
    return text;
}

// --- descriptor ----------------------------------------------------------------

struct DescriptorOptions {
    int size = 64;
    std::string format = "hex";
};

void print_descriptor(const DescriptorOptions& o) {
    const auto size = o.size == 1024 ? hid::ReportSize::kHighSpeed : hid::ReportSize::kFullSpeed;
    const auto d = hid::report_descriptor(size);
    if (o.format == "bin") {
        std::cout.write(reinterpret_cast<const char*>(d.data()), static_cast<std::streamsize>(d.size()));
        std::cout.flush();
        return;
    }
    if (o.format == "c") {
        std::cout << "// emask HID report descriptor: " << o.size << "-byte reports, protocol version "
                  << hid::kProtocolVersion << ", " << d.size() << " bytes (docs/protocol.md 1.2)\n"
                  << "static const unsigned char emask_hid_report_descriptor_" << o.size << "[" << d.size()
                  << "] = {\n";
        for (std::size_t i = 0; i < d.size(); ++i) {
            std::cout << (i % 12 == 0 ? "    " : " ") << hex_byte(d[i], true) << ',';
            if (i % 12 == 11 || i + 1 == d.size()) std::cout << '\n';
        }
        std::cout << "};\n";
        return;
    }
    for (std::size_t i = 0; i < d.size(); ++i) {
        std::cout << hex_byte(d[i], false) << (i % 16 == 15 || i + 1 == d.size() ? '\n' : ' ');
    }
}

// --- capacity -------------------------------------------------------------------

struct CapacityOptions {
    std::vector<std::size_t> spots;
};

struct Link {
    const char* label;
    hid::ReportSize size;
    std::uint32_t interval_us;
};

constexpr std::array kLinks{
    Link{"FS 64 B, 1 ms", hid::ReportSize::kFullSpeed, hid::kFullSpeedMinIntervalUs},
    Link{"FS 64 B, 10 ms (Debian 12 f_hid)", hid::ReportSize::kFullSpeed, hid::kDebian12FullSpeedIntervalUs},
    Link{"HS 1024 B, 1 ms (Debian 12 f_hid)", hid::ReportSize::kHighSpeed, hid::kDebian12HighSpeedIntervalUs},
    Link{"HS 1024 B, 125 us", hid::ReportSize::kHighSpeed, hid::kHighSpeedMinIntervalUs},
};

std::string capacity_cell(std::size_t spots, const Link& link) {
    if (!hid::frame_fits(spots, link.size)) return "does not fit";
    char text[64];
    std::snprintf(text, sizeof text, "%zu / %.2f", hid::reports_per_frame(spots, link.size),
                  hid::max_frame_rate_hz(spots, link.size, link.interval_us));
    return text;
}

void print_capacity(const CapacityOptions& o) {
    constexpr auto kFs = hid::ReportSize::kFullSpeed;
    constexpr auto kHs = hid::ReportSize::kHighSpeed;
    std::cout << "Records per report (64 B / 1024 B):\n"
              << "  spots per CentroidFrame    " << hid::spots_per_report(kFs) << " / "
              << hid::spots_per_report(kHs) << "\n"
              << "  max spots per frame        " << hid::max_spots_per_frame(kFs) << " / "
              << hid::max_spots_per_frame(kHs) << "\n"
              << "  seeds per set-spots        " << hid::seeds_per_command(kFs) << " / "
              << hid::seeds_per_command(kHs) << "\n"
              << "  reply payload bytes        " << hid::reply_payload_capacity(kFs) << " / "
              << hid::reply_payload_capacity(kHs) << "\n"
              << "  sessions per reply part    " << hid::session_entries_per_reply(kFs) << " / "
              << hid::session_entries_per_reply(kHs) << "\n"
              << "  bytes per BlobChunk        " << hid::blob_data_capacity(kFs) << " / "
              << hid::blob_data_capacity(kHs) << "\n\n"
              << "Reports per frame / max frame rate (Hz), one report per polling interval:\n\n";
    std::cout << "| Spots |";
    for (const Link& l : kLinks) std::cout << ' ' << l.label << " |";
    std::cout << "\n|------:|";
    for (std::size_t i = 0; i < kLinks.size(); ++i) std::cout << "---:|";
    std::cout << '\n';
    for (std::size_t n : o.spots) {
        char first[16];
        std::snprintf(first, sizeof first, "| %5zu |", n);
        std::cout << first;
        for (const Link& l : kLinks) std::cout << ' ' << capacity_cell(n, l) << " |";
        std::cout << '\n';
    }
}

// --- selftest -------------------------------------------------------------------

struct SelftestCommandOptions {
    std::size_t iterations = 1000;
    std::uint32_t seed = 1;
};

void run_selftest(const SelftestCommandOptions& o) {
    const SelftestOptions options{o.iterations, o.seed};
    std::size_t failures = 0;
    for (const FormatSelftest& f : format_selftests()) {
        const SelftestResult r = f.run(options);
        for (const std::string& line : r.summary) std::cout << r.format << ": " << line << '\n';
        for (const std::string& line : r.failures)
            std::cerr << "emask protocol selftest: " << r.format << ": " << line << '\n';
        if (r.failure_count > r.failures.size()) {
            std::cerr << "emask protocol selftest: " << r.format << ": ... and "
                      << r.failure_count - r.failures.size() << " more failures\n";
        }
        failures += r.failure_count;
    }
    std::cout << "selftest (seed " << o.seed << ", " << o.iterations
              << " iterations): " << (failures == 0 ? "ok" : std::to_string(failures) + " FAILURES") << '\n';
    if (failures != 0) throw CLI::RuntimeError(1);
}

}  // namespace

std::span<const FormatSelftest> format_selftests() { return kFormatSelftests; }

void add_protocol_command(CLI::App& app) {
    auto* cmd = app.add_subcommand("protocol", "Inspect the device/host wire protocol");
    cmd->require_subcommand(1);

    auto descriptor = std::make_shared<DescriptorOptions>();
    auto* desc = cmd->add_subcommand("descriptor", "Print the USB-HID report descriptor");
    desc->add_option("--size", descriptor->size, "Report size in bytes (64 = full speed, 1024 = high speed)")
        ->check(CLI::IsMember({64, 1024}))
        ->capture_default_str();
    desc->add_option("--format", descriptor->format, "hex, c (an array initializer) or bin (raw bytes)")
        ->check(CLI::IsMember({"hex", "c", "bin"}))
        ->capture_default_str();
    desc->callback([descriptor] { print_descriptor(*descriptor); });

    auto capacity = std::make_shared<CapacityOptions>();
    auto* cap =
        cmd->add_subcommand("capacity", "Print how many spots fit a report and the frame rates they allow");
    cap->add_option("--spots", capacity->spots, "Spot counts to tabulate (repeatable)")
        ->check(CLI::Range(std::size_t{0}, std::size_t{65535}));
    cap->callback([capacity] {
        if (capacity->spots.empty()) capacity->spots = {1, 8, 16, 32, 64, 71, 128, 256, 510, 1024};
        print_capacity(*capacity);
    });

    auto selftest = std::make_shared<SelftestCommandOptions>();
    auto* self = cmd->add_subcommand("selftest", "Round-trip randomized messages of every wire format");
    self->add_option("--iterations", selftest->iterations, "Messages per type and report size")
        ->check(CLI::Range(std::size_t{1}, std::size_t{10000000}))
        ->capture_default_str();
    self->add_option("--seed", selftest->seed, "Random seed")->capture_default_str();
    self->callback([selftest] { run_selftest(*selftest); });
}

}  // namespace emask::host
