// emask-hid-descriptor: writes the protocol's HID report descriptor as raw
// bytes, for the gadget's configfs report_desc attribute
// (boards/common/usb-gadget/emask-gadget) and for packaging as
// /usr/share/emask/hid-report-descriptor-{64,1024}.bin. Depends on nothing but
// the protocol, so it cannot drift from what the firmware encodes.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "emask/protocol/hid/descriptor.hpp"

namespace {

namespace hid = emask::protocol::hid;

// Writes all of `bytes` to `out` and closes it if it is not stdout. Returns
// false with errno set on failure.
bool write_all(std::FILE* out, std::span<const std::uint8_t> bytes) {
    const bool wrote = std::fwrite(bytes.data(), 1, bytes.size(), out) == bytes.size();
    const int write_err = errno;
    const bool flushed = out == stdout ? std::fflush(out) == 0 : std::fclose(out) == 0;
    if (!wrote) errno = write_err;
    return wrote && flushed;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "emask-hid-descriptor: write the emask HID report descriptor (raw bytes) for the f_hid gadget's "
        "report_desc"};
    app.set_version_flag("--version", EMASK_VERSION);
    int size = 0;
    std::string out_path;
    app.add_option("--size", size,
                   "report size N in bytes, including the Report ID: 64 (full speed) or 1024 "
                   "(high speed)")
        ->required()
        ->check(CLI::IsMember({64, 1024}));
    app.add_option("--out", out_path, "write to FILE instead of stdout");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }

    const auto report_size = hid::report_size_for_length(static_cast<std::size_t>(size));
    if (!report_size) {  // unreachable after the IsMember check; kept so a bad size never writes
        std::cerr << "emask-hid-descriptor: --size must be 64 or 1024\n";
        return 1;
    }
    const auto bytes = hid::report_descriptor(*report_size);
    std::FILE* out = out_path.empty() ? stdout : std::fopen(out_path.c_str(), "wb");
    if (out == nullptr || !write_all(out, bytes)) {
        std::cerr << "emask-hid-descriptor: cannot write " << (out_path.empty() ? "stdout" : out_path) << ": "
                  << std::strerror(errno) << "\n";
        return 1;
    }
    return 0;
}
