// Parsing of rtu:/tcp: link URLs. Everything libmodbus would accept silently
// and get wrong (an unknown baud rate becomes 9600, 7 data bits, stop bits
// other than 1 become 2) is refused here with a message naming the key.
#include <arpa/inet.h>

#include <array>
#include <string>

#include "emask/drivers/device_url.hpp"
#include "emask/drivers/modbus_link.hpp"

namespace emask::drivers {
namespace {

// The rates libmodbus 3.1.6 maps to termios constants on Linux
// (_modbus_rtu_connect); anything else it replaces by B9600 without an error.
// Note that 2000000 is not among them.
constexpr std::array<int, 23> kKnownBauds = {
    110,    300,    600,    1200,   2400,    4800,    9600,    19200,   38400,   57600,   115200, 230400,
    460800, 500000, 576000, 921600, 1000000, 1152000, 1500000, 2500000, 3000000, 3500000, 4000000};

Status invalid(std::string_view what, std::string_view url, const std::string& why) {
    return Status(StatusCode::kInvalidArgument,
                  std::string(what) + " = \"" + std::string(url) + "\": " + why);
}

bool known_baud(long long baud) noexcept {
    for (int b : kKnownBauds) {
        if (b == baud) return true;
    }
    return false;
}

std::string baud_list() {
    std::string s;
    for (int b : kKnownBauds) {
        if (!s.empty()) s += ' ';
        s += std::to_string(b);
    }
    return s;
}

Status parse_rtu(const DeviceUrl& url, std::string_view what, ModbusLinkConfig& cfg) {
    if (url.fields.size() < 4 || url.fields.size() > 5)
        return invalid(what, url.text,
                       "expected rtu:DEVICE:BAUD:FORMAT:SLAVE[:rs485], e.g. rtu:/dev/ttyUSB0:115200:8N1:1");
    cfg.transport = ModbusTransport::kRtu;
    cfg.device = url.fields[0];
    if (cfg.device.empty()) return invalid(what, url.text, "empty serial device");

    auto baud = parse_int_field(url.fields[1], 1, 4'000'000, std::string(what) + " baud rate");
    if (!baud) return baud.status();
    if (!known_baud(*baud))
        return invalid(
            what, url.text,
            "baud rate " + url.fields[1] +
                " is not supported (libmodbus would silently use 9600); use one of: " + baud_list());
    cfg.baud = static_cast<int>(*baud);

    const std::string& format = url.fields[2];
    if (format.size() != 3)
        return invalid(what, url.text,
                       "serial format \"" + format + "\" must look like 8N1 (data bits, parity, stop bits)");
    if (format[0] != '8')
        return invalid(what, url.text, "serial format \"" + format + "\": Modbus RTU needs 8 data bits");
    if (format[1] != 'N' && format[1] != 'E' && format[1] != 'O')
        return invalid(what, url.text,
                       "serial format \"" + format + "\": parity must be N (none), E (even) or O (odd)");
    if (format[2] != '1' && format[2] != '2')
        return invalid(what, url.text, "serial format \"" + format + "\": stop bits must be 1 or 2");
    cfg.data_bits = 8;
    cfg.parity = format[1];
    cfg.stop_bits = format[2] - '0';

    auto slave = parse_int_field(url.fields[3], 1, 247, std::string(what) + " slave id");
    if (!slave) return slave.status();
    cfg.slave_id = static_cast<int>(*slave);

    if (url.fields.size() == 5) {
        if (url.fields[4] != "rs485")
            return invalid(what, url.text,
                           "unknown option \"" + url.fields[4] + "\" (the only one is rs485)");
        cfg.rs485 = true;
    }
    return Status::ok();
}

Status parse_tcp(const DeviceUrl& url, std::string_view what, ModbusLinkConfig& cfg) {
    if (url.fields.size() != 3)
        return invalid(what, url.text, "expected tcp:IPV4:PORT:UNIT, e.g. tcp:127.0.0.1:1502:1");
    cfg.transport = ModbusTransport::kTcp;
    cfg.host = url.fields[0];
    in_addr addr{};
    if (::inet_pton(AF_INET, cfg.host.c_str(), &addr) != 1)
        return invalid(what, url.text, "host \"" + cfg.host + "\" is not an IPv4 address");

    auto port = parse_int_field(url.fields[1], 1, 65535, std::string(what) + " TCP port");
    if (!port) return port.status();
    cfg.port = static_cast<int>(*port);

    auto unit = parse_int_field(url.fields[2], 1, 255, std::string(what) + " unit id");
    if (!unit) return unit.status();
    if (*unit > 247 && *unit != 255)
        return invalid(what, url.text, "unit id " + url.fields[2] + " must be 1..247 or 255");
    cfg.slave_id = static_cast<int>(*unit);
    return Status::ok();
}

}  // namespace

Expected<ModbusLinkConfig> parse_modbus_url(std::string_view text, std::string_view what) {
    auto url = parse_device_url(text, what);
    if (!url) return url.status();
    ModbusLinkConfig cfg;
    cfg.url = url->text;
    cfg.what = std::string(what);
    Status st;
    if (url->scheme == "rtu") {
        st = parse_rtu(*url, what, cfg);
    } else if (url->scheme == "tcp") {
        st = parse_tcp(*url, what, cfg);
    } else {
        st = invalid(what, text, "unknown Modbus scheme \"" + url->scheme + "\" (expected rtu: or tcp:)");
    }
    if (!st) return st;
    return cfg;
}

}  // namespace emask::drivers
