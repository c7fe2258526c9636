// Host-side HidEndpoint on hidapi 0.13.1 (hidraw); see hidapi_endpoint.hpp.
#include "emask/drivers/hidapi_endpoint.hpp"

#include <fcntl.h>
#include <hidapi/hidapi.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <string>
#include <utility>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/unique_fd.hpp"
#include "emask/protocol/hid/descriptor.hpp"
#include "hid_wait.hpp"
#include "hidapi_session.hpp"

namespace emask::drivers {

namespace hid = emask::protocol::hid;

bool is_hidraw_path(std::string_view path) noexcept {
    constexpr std::string_view kPrefix = "/dev/hidraw";
    if (path.size() <= kPrefix.size() || path.substr(0, kPrefix.size()) != kPrefix) return false;
    for (char c : path.substr(kPrefix.size())) {
        if (c < '0' || c > '9') return false;
    }
    return true;
}

std::string hidraw_descriptor_sysfs_path(std::string_view path) {
    const std::string_view node = path.substr(path.rfind('/') + 1);
    return "/sys/class/hidraw/" + std::string(node) + "/device/report_descriptor";
}

std::optional<ReportSize> report_size_for_descriptor(std::span<const std::uint8_t> descriptor) noexcept {
    for (ReportSize size : hid::kReportSizes) {
        const auto ours = hid::report_descriptor(size);
        if (descriptor.size() == ours.size() && std::equal(ours.begin(), ours.end(), descriptor.begin()))
            return size;
    }
    return std::nullopt;
}

std::string wide_to_utf8(const wchar_t* text) {
    std::string out;
    if (text == nullptr) return out;
    for (; *text != L'\0'; ++text) {
        auto cp = static_cast<std::uint32_t>(*text);
        if (cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) cp = 0xFFFD;
        if (cp < 0x80) {
            out += static_cast<char>(cp);
        } else if (cp < 0x800) {
            out += static_cast<char>(0xC0 | (cp >> 6));
            out += static_cast<char>(0x80 | (cp & 0x3F));
        } else if (cp < 0x10000) {
            out += static_cast<char>(0xE0 | (cp >> 12));
            out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
            out += static_cast<char>(0x80 | (cp & 0x3F));
        } else {
            out += static_cast<char>(0xF0 | (cp >> 18));
            out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
            out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
            out += static_cast<char>(0x80 | (cp & 0x3F));
        }
    }
    return out;
}

bool hidapi_error_means_unplugged(std::string_view text) {
    // hid_read_timeout's poll error text, and the strerror() texts hidapi
    // passes on when the hidraw node is gone (hidraw: ENODEV; usbhid: EIO,
    // ESHUTDOWN, EPIPE).
    if (text.find("disconnected") != std::string_view::npos) return true;
    for (int err : {ENODEV, EIO, ESHUTDOWN, EPIPE}) {
        if (text.find(std::strerror(err)) != std::string_view::npos) return true;
    }
    return false;
}

namespace {

struct HidCloser {
    void operator()(hid_device* dev) const noexcept { hid_close(dev); }
};
using HidHandle = std::unique_ptr<hid_device, HidCloser>;

std::string quoted(std::string_view config_key, std::string_view url) {
    return std::string(config_key) + " = \"" + std::string(url) + "\"";
}

// Enumerates with the session already held. Errors: kIo.
Expected<std::vector<HidDeviceInfo>> enumerate_locked(std::uint16_t vendor_id, std::uint16_t product_id) {
    const std::lock_guard lock(HidApiSession::global_calls());
    hid_device_info* list = hid_enumerate(vendor_id, product_id);
    std::vector<HidDeviceInfo> out;
    if (list == nullptr) {
        // NULL is both "none" and "failed"; only the text tells them apart.
        const std::string why = wide_to_utf8(hid_error(nullptr));
        if (why.empty() || why == "Success" || why.find("No HID devices") != std::string::npos) return out;
        return Status(StatusCode::kIo, "hidapi: hid_enumerate failed: " + why);
    }
    for (const hid_device_info* d = list; d != nullptr; d = d->next) {
        if (d->vendor_id != vendor_id || d->product_id != product_id) continue;
        HidDeviceInfo info;
        info.path = d->path != nullptr ? d->path : "";
        info.vendor_id = d->vendor_id;
        info.product_id = d->product_id;
        info.release_bcd = d->release_number;
        info.serial = wide_to_utf8(d->serial_number);
        info.manufacturer = wide_to_utf8(d->manufacturer_string);
        info.product = wide_to_utf8(d->product_string);
        info.interface_number = d->interface_number;
        info.usage_page = d->usage_page;
        info.usage = d->usage;
        out.push_back(std::move(info));
    }
    hid_free_enumeration(list);
    return out;
}

// The report size the device at `path` (a hidraw node) declares.
// Errors: kIo (sysfs unreadable), kProtocol (not our descriptor).
Expected<ReportSize> read_report_size(const std::string& path) {
    const std::string sysfs = hidraw_descriptor_sysfs_path(path);
    const auto cannot_read = [&](int err) {
        return Status::from_errno(
            err, "cannot read " + sysfs + " (needed to learn the report size of " + path + ")");
    };
    UniqueFd fd(::open(sysfs.c_str(), O_RDONLY | O_CLOEXEC));
    if (!fd) return cannot_read(errno);
    // HID_MAX_DESCRIPTOR_SIZE is 4096; one byte more tells a longer one apart.
    std::array<std::uint8_t, 4097> buf{};
    std::size_t got = 0;
    while (got < buf.size()) {
        const ssize_t n = ::read(fd.get(), buf.data() + got, buf.size() - got);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return cannot_read(errno);
        if (n == 0) break;
        got += static_cast<std::size_t>(n);
    }
    const std::span<const std::uint8_t> bytes(buf.data(), got);
    if (auto size = report_size_for_descriptor(bytes)) return *size;
    return Status(StatusCode::kProtocol,
                  path + ": its " + std::to_string(bytes.size()) +
                      "-byte report descriptor is not the emask protocol's for 64- or 1024-byte reports "
                      "(another device with these ids, or firmware of another protocol version?)");
}

struct OpenedDevice {
    HidHandle handle;
    HidDeviceInfo info;
    ReportSize size = ReportSize::kHighSpeed;
};

// Finds and opens the device: by `serial` when not empty, else the first.
Expected<OpenedDevice> open_device(const HidApiUrl& url, const std::string& serial,
                                   std::string_view config_key) {
    const std::string where = quoted(config_key, url.url);
    const std::string ids = format_usb_id(url.vendor_id, url.product_id);
    auto devices = enumerate_locked(url.vendor_id, url.product_id);
    if (!devices) return Status(devices.status()).prefix(where);
    const HidDeviceInfo* pick = nullptr;
    for (const HidDeviceInfo& d : *devices) {
        if (serial.empty() || d.serial == serial) {
            pick = &d;
            break;
        }
    }
    if (pick == nullptr) {
        if (devices->empty() || serial.empty()) {
            return Status(StatusCode::kNotFound,
                          where + ": no HID device " + ids +
                              " found (is the appliance plugged in? udev rule installed?)");
        }
        std::string present;
        for (const HidDeviceInfo& d : *devices)
            present += (present.empty() ? "\"" : ", \"") + d.serial + "\"";
        return Status(StatusCode::kNotFound, where + ": no HID device " + ids + " with serial \"" + serial +
                                                 "\" found (present: " + present + ")");
    }
    OpenedDevice out;
    out.info = *pick;
    if (!is_hidraw_path(out.info.path)) {
        // hidapi 0.13.1 would write into freed memory (libusb/hidapi #542).
        return Status(StatusCode::kUnsupported,
                      where + ": refusing to open \"" + out.info.path + "\", not a /dev/hidrawN node");
    }
    if (::access(out.info.path.c_str(), R_OK | W_OK) != 0) {
        const int err = errno;
        if (err == EACCES || err == EPERM) {
            return Status(StatusCode::kPermission,
                          where + ": cannot open " + out.info.path +
                              " read-write: permission denied (install boards/common/udev/70-emask.rules, "
                              "be in group plugdev, then replug)");
        }
        if (err == ENOENT) {
            return Status(StatusCode::kNotFound, where + ": " + out.info.path + " went away (unplugged?)");
        }
    }
    auto size = read_report_size(out.info.path);
    if (!size) return Status(size.status()).prefix(where);
    out.size = *size;
    {
        const std::lock_guard lock(HidApiSession::global_calls());
        out.handle.reset(hid_open_path(out.info.path.c_str()));
        if (!out.handle) {
            return Status(StatusCode::kIo, where + ": hid_open_path(" + out.info.path +
                                               "): " + wide_to_utf8(hid_error(nullptr)));
        }
    }
    return out;
}

class HidApiEndpoint final : public HidEndpoint {
public:
    HidApiEndpoint(std::shared_ptr<HidApiSession> session, HidApiUrl url, std::string config_key,
                   const HidApiOptions& options, OpenedDevice opened)
        : session_(std::move(session)),
          url_(std::move(url)),
          config_key_(std::move(config_key)),
          options_(options),
          size_(opened.size) {
        take(std::move(opened));
    }

    const std::string& url() const noexcept override { return url_.url; }
    HidSide side() const noexcept override { return HidSide::kHost; }
    ReportSize report_size() const noexcept override { return size_; }
    int fd() const noexcept override { return -1; }  // hidapi 0.13.1 keeps its fd to itself
    HidLinkState state() const noexcept override { return handle_ ? HidLinkState::kUp : HidLinkState::kDown; }
    HidEndpointStats stats() const noexcept override { return stats_; }

    Status send(std::span<const std::uint8_t> report, std::int32_t /*timeout_ms: see header*/) override {
        if (Status s = validate_outgoing_report(report, size_, HidSide::kHost); !s) return s.prefix(url_.url);
        bool reopened = false;
        if (!handle_) {
            if (!look_again()) return not_delivered(gone_status());
            reopened = true;
        }
        while (true) {
            const int n = hid_write(handle_.get(), report.data(), report.size());
            if (n == static_cast<int>(report.size())) {
                ++stats_.reports_sent;
                return Status::ok();
            }
            if (n >= 0) {
                ++stats_.short_writes;
                return not_delivered(Status(StatusCode::kIo, url_.url + ": short write: hid_write took " +
                                                                 std::to_string(n) + " of " +
                                                                 std::to_string(report.size()) + " bytes"));
            }
            const std::string why = wide_to_utf8(hid_error(handle_.get()));
            if (!hidapi_error_means_unplugged(why))
                return not_delivered(Status(StatusCode::kIo, url_.url + ": hid_write: " + why));
            handle_.reset();
            if (!reopened && look_again()) {
                reopened = true;
                continue;
            }
            return not_delivered(unplugged_status(why));
        }
    }

    Expected<std::size_t> receive(std::span<std::uint8_t> buffer, std::int32_t timeout_ms) override {
        if (Status s = check_receive_buffer(buffer.size(), report_size(), url_.url); !s) return s;
        const std::size_t n_bytes = report_bytes();
        if (!handle_ && !look_again()) return gone_status();
        const int n =
            hid_read_timeout(handle_.get(), buffer.data(), buffer.size(), timeout_ms < 0 ? -1 : timeout_ms);
        if (n == 0) return hid_receive_timeout();
        if (n > 0) {
            if (static_cast<std::size_t>(n) != n_bytes) {
                ++stats_.reports_malformed;
                return check_received_length(static_cast<std::size_t>(n), size_).prefix(url_.url);
            }
            ++stats_.reports_received;
            return n_bytes;
        }
        const std::string why = wide_to_utf8(hid_error(handle_.get()));
        if (!hidapi_error_means_unplugged(why))
            return Status(StatusCode::kIo, url_.url + ": hid_read: " + why);
        handle_.reset();
        return unplugged_status(why);
    }

    Status reopen() override {
        handle_.reset();
        auto opened = open_device(url_, serial_, config_key_);
        if (!opened) return opened.status();
        if (Status s = check_same_size(*opened); !s) return s;
        take(std::move(*opened));
        ++stats_.reopens;
        return Status::ok();
    }

private:
    void take(OpenedDevice opened) {
        handle_ = std::move(opened.handle);
        info_ = std::move(opened.info);
        // Reopen the same appliance after an unplug, even if the URL did not
        // name one and another one is plugged in.
        serial_ = url_.serial.empty() ? info_.serial : url_.serial;
    }

    Status check_same_size(const OpenedDevice& opened) const {
        if (opened.size == size_) return Status::ok();
        return Status(StatusCode::kProtocol,
                      url_.url + ": the device came back with " +
                          std::to_string(hid::report_bytes(opened.size)) + "-byte reports instead of " +
                          std::to_string(hid::report_bytes(size_)) +
                          " (gadget set up again at another speed?); open the endpoint again");
    }

    // Re-enumerates and reopens, at most once per reopen interval (an
    // enumeration walks udev). True when a handle is open afterwards.
    bool look_again() {
        const MonotonicUs now = monotonic_now_us();
        const auto interval_us =
            static_cast<MonotonicUs>(options_.reopen_interval_ms > 0 ? options_.reopen_interval_ms : 0) *
            1000U;
        if (looked_ && now - last_look_us_ < interval_us) return false;
        looked_ = true;
        last_look_us_ = now;
        auto opened = open_device(url_, serial_, config_key_);
        if (!opened || !check_same_size(*opened)) return false;
        take(std::move(*opened));
        ++stats_.reopens;
        return true;
    }

    Status not_delivered(Status status) {
        ++stats_.reports_not_delivered;
        return status;
    }

    Status unplugged_status(const std::string& why) const {
        return Status(StatusCode::kDisconnected, url_.url + ": " + info_.path + " was unplugged (" + why +
                                                     "); it is reopened when it is back");
    }

    Status gone_status() const {
        return Status(StatusCode::kDisconnected, url_.url + ": no HID device " +
                                                     format_usb_id(url_.vendor_id, url_.product_id) +
                                                     (serial_.empty() ? "" : " serial \"" + serial_ + "\"") +
                                                     " plugged in (is the appliance connected?)");
    }

    std::shared_ptr<HidApiSession> session_;  // declared first: hid_close() before hid_exit()
    HidApiUrl url_;
    std::string config_key_;
    HidApiOptions options_;
    ReportSize size_;
    HidHandle handle_;
    HidDeviceInfo info_;
    std::string serial_;
    HidEndpointStats stats_;
    bool looked_ = false;
    MonotonicUs last_look_us_ = 0;
};

}  // namespace

Expected<std::vector<HidDeviceInfo>> enumerate_hid_devices(std::uint16_t vendor_id,
                                                           std::uint16_t product_id) {
    if (vendor_id == 0 || product_id == 0) {
        return Status(StatusCode::kInvalidArgument, "hidapi: USB id " + format_usb_id(vendor_id, product_id) +
                                                        ": 0 would match any device");
    }
    auto session = HidApiSession::acquire();
    if (!session) return session.status();
    return enumerate_locked(vendor_id, product_id);
}

Expected<std::unique_ptr<HidEndpoint>> open_hidapi_endpoint(const HidApiUrl& url, std::string_view config_key,
                                                            const HidApiOptions& options) {
    auto session = HidApiSession::acquire();
    if (!session) return Status(session.status()).prefix(quoted(config_key, url.url));
    auto opened = open_device(url, url.serial, config_key);
    if (!opened) return opened.status();
    return std::unique_ptr<HidEndpoint>(std::make_unique<HidApiEndpoint>(
        std::move(*session), url, std::string(config_key), options, std::move(*opened)));
}

}  // namespace emask::drivers
