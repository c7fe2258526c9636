#include "emask/drivers/hid_endpoint.hpp"

#include <cstdio>
#include <string>

#include "emask/drivers/device_url.hpp"
#include "emask/drivers/hid_url.hpp"
#include "emask/drivers/hidapi_endpoint.hpp"
#include "emask/drivers/hidg_endpoint.hpp"
#include "hidsock_endpoint.hpp"

namespace emask::drivers {

namespace hid = emask::protocol::hid;

const char* to_string(HidSide side) noexcept {
    switch (side) {
        case HidSide::kDevice: return "device";
        case HidSide::kHost: return "host";
    }
    return "unknown";
}

const char* to_string(HidLinkState state) noexcept {
    switch (state) {
        case HidLinkState::kUp: return "up";
        case HidLinkState::kNoPeer: return "no-peer";
        case HidLinkState::kDown: return "down";
    }
    return "unknown";
}

Status validate_outgoing_report(std::span<const std::uint8_t> report, ReportSize size, HidSide side) {
    const std::size_t n = hid::report_bytes(size);
    if (report.size() != n) {
        return Status(StatusCode::kInvalidArgument, "report is " + std::to_string(report.size()) +
                                                        " bytes, expected exactly " + std::to_string(n) +
                                                        " (N includes the Report ID byte)");
    }
    const hid::Direction sends = side == HidSide::kDevice ? hid::Direction::kInput : hid::Direction::kOutput;
    const hid::ReportSpec* spec = hid::find_report_spec(report[0]);
    const char* direction = sends == hid::Direction::kInput ? "input" : "output";
    char id[8];
    std::snprintf(id, sizeof id, "0x%02x", report[0]);
    if (spec == nullptr) {
        return Status(StatusCode::kInvalidArgument,
                      std::string("report id ") + id + " is not defined by the protocol (the " +
                          to_string(side) + " sends " + direction + " reports)");
    }
    if (spec->direction != sends) {
        return Status(StatusCode::kInvalidArgument,
                      std::string("report id ") + id + " (" + spec->name + ") is not an " + direction +
                          " report (the " + to_string(side) + " sends " + direction + " reports)");
    }
    return Status::ok();
}

Status check_received_length(std::size_t length, ReportSize size) {
    const std::size_t n = hid::report_bytes(size);
    if (length == n) return Status::ok();
    return Status(StatusCode::kProtocol, "received a " + std::to_string(length) + "-byte report, expected " +
                                             std::to_string(n) +
                                             " (do both sides use the same report size?)");
}

Status check_receive_buffer(std::size_t buffer_bytes, ReportSize size, std::string_view url) {
    const std::size_t n = hid::report_bytes(size);
    if (buffer_bytes >= n) return Status::ok();
    return Status(StatusCode::kInvalidArgument, std::string(url) + ": receive buffer of " +
                                                    std::to_string(buffer_bytes) + " bytes, need " +
                                                    std::to_string(n));
}

namespace {

Status wrong_side(std::string_view url, std::string_view config_key, const std::string& why) {
    return Status(StatusCode::kInvalidArgument,
                  std::string(config_key) + " = \"" + std::string(url) + "\": " + why);
}

Expected<std::unique_ptr<HidEndpoint>> open_hidsock(std::string_view url, std::string_view config_key,
                                                    HidSide side) {
    auto hidsock = parse_hidsock_url(url, config_key);
    if (!hidsock) return hidsock.status();
    return open_hidsock_endpoint(*hidsock, side, config_key);
}

}  // namespace

Expected<std::unique_ptr<HidEndpoint>> open_hid_device_endpoint(std::string_view url,
                                                                std::string_view config_key) {
    auto parsed = parse_device_url(url, config_key);
    if (!parsed) return parsed.status();
    if (parsed->scheme == "hidg") {
        auto hidg = parse_hidg_url(url, config_key);
        if (!hidg) return hidg.status();
        return open_hidg_endpoint(*hidg, config_key);
    }
    if (parsed->scheme == "hidsock") return open_hidsock(url, config_key, HidSide::kDevice);
    if (parsed->scheme == "hidapi") {
        return wrong_side(url, config_key,
                          "hidapi: is the host side; the appliance uses hidg:/dev/hidgN[:64|1024]");
    }
    return wrong_side(url, config_key,
                      ("unknown device-side HID backend \"" + parsed->scheme +
                       "\" (expected hidg:/dev/hidgN[:64|1024] or hidsock:PATH)"));
}

Expected<std::unique_ptr<HidEndpoint>> open_hid_host_endpoint(std::string_view url,
                                                              std::string_view config_key) {
    auto parsed = parse_device_url(url, config_key);
    if (!parsed) return parsed.status();
    if (parsed->scheme == "hidapi") {
        auto hidapi = parse_hidapi_url(url, config_key);
        if (!hidapi) return hidapi.status();
        return open_hidapi_endpoint(*hidapi, config_key);
    }
    if (parsed->scheme == "hidsock") return open_hidsock(url, config_key, HidSide::kHost);
    if (parsed->scheme == "hidg") {
        return wrong_side(url, config_key,
                          "hidg: is the appliance side; the host uses hidapi:VID:PID[:SERIAL]");
    }
    return wrong_side(url, config_key,
                      ("unknown host-side HID backend \"" + parsed->scheme +
                       "\" (expected hidapi:VID:PID[:SERIAL] or hidsock:PATH)"));
}

}  // namespace emask::drivers
