#include "emask/protocol/sim/hello.hpp"

#include <algorithm>

#include "emask/protocol/bytes.hpp"

namespace emask::protocol::sim {
namespace {

constexpr std::array<std::uint8_t, 4> kHelloMagic{'E', 'M', 'S', 'M'};
constexpr std::array<std::uint8_t, 4> kWelcomeMagic{'E', 'M', 'S', 'W'};

bool valid_service(std::uint8_t v) noexcept { return v >= 1 && v <= 4; }
bool valid_role(std::uint8_t v) noexcept { return v <= 2; }
bool valid_status(std::uint8_t v) noexcept { return v <= 4; }

}  // namespace

const char* to_string(SimService service) noexcept {
    switch (service) {
        case SimService::kCan: return "simcan";
        case SimService::kGpio: return "simgpio";
        case SimService::kCamera: return "simcam";
        case SimService::kHid: return "hidsock";
    }
    return "unknown";
}

const char* to_string(SimRole role) noexcept {
    switch (role) {
        case SimRole::kPeer: return "peer";
        case SimRole::kDevice: return "device";
        case SimRole::kHost: return "host";
    }
    return "unknown";
}

const char* to_string(WelcomeStatus status) noexcept {
    switch (status) {
        case WelcomeStatus::kOk: return "ok";
        case WelcomeStatus::kWrongService: return "wrong-service";
        case WelcomeStatus::kBadVersion: return "bad-version";
        case WelcomeStatus::kRoleTaken: return "role-taken";
        case WelcomeStatus::kRefused: return "refused";
    }
    return "unknown";
}

std::array<std::uint8_t, kHelloBytes> encode_hello(const Hello& hello) noexcept {
    std::array<std::uint8_t, kHelloBytes> out{};
    std::copy(kHelloMagic.begin(), kHelloMagic.end(), out.begin());
    out[4] = hello.version;
    out[5] = static_cast<std::uint8_t>(hello.service);
    out[6] = static_cast<std::uint8_t>(hello.role);
    return out;  // bytes 7..11 stay zero (reserved)
}

Result<Hello> decode_hello(std::span<const std::uint8_t> bytes) noexcept {
    if (bytes.size() != kHelloBytes) return fail(ErrorCode::kWrongLength, "Hello", 0);
    if (!std::equal(kHelloMagic.begin(), kHelloMagic.end(), bytes.begin()))
        return fail(ErrorCode::kBadMagic, "Hello.magic", 0);
    if (!valid_service(bytes[5])) return fail(ErrorCode::kFieldOutOfRange, "Hello.service", 5);
    if (!valid_role(bytes[6])) return fail(ErrorCode::kFieldOutOfRange, "Hello.role", 6);
    for (std::size_t i = 7; i < kHelloBytes; ++i)
        if (bytes[i] != 0) return fail(ErrorCode::kBadMagic, "Hello.reserved", i);
    return Hello{bytes[4], static_cast<SimService>(bytes[5]), static_cast<SimRole>(bytes[6])};
}

std::string encode_welcome(const Welcome& welcome) {
    const std::size_t n = std::min(welcome.text.size(), kWelcomeTextMax);
    std::string out(kWelcomeHeaderBytes + n, '\0');
    auto* p = reinterpret_cast<std::uint8_t*>(out.data());
    std::copy(kWelcomeMagic.begin(), kWelcomeMagic.end(), p);
    p[4] = welcome.version;
    p[5] = static_cast<std::uint8_t>(welcome.service);
    p[6] = static_cast<std::uint8_t>(welcome.status);
    store_le<std::uint32_t>(p + 8, static_cast<std::uint32_t>(n));
    std::copy_n(welcome.text.data(), n, out.data() + kWelcomeHeaderBytes);
    return out;
}

Result<Welcome> decode_welcome(std::span<const std::uint8_t> bytes) {
    if (bytes.size() < kWelcomeHeaderBytes) return fail(ErrorCode::kWrongLength, "Welcome", 0);
    if (!std::equal(kWelcomeMagic.begin(), kWelcomeMagic.end(), bytes.begin()))
        return fail(ErrorCode::kBadMagic, "Welcome.magic", 0);
    if (!valid_service(bytes[5])) return fail(ErrorCode::kFieldOutOfRange, "Welcome.service", 5);
    if (!valid_status(bytes[6])) return fail(ErrorCode::kFieldOutOfRange, "Welcome.status", 6);
    if (bytes[7] != 0) return fail(ErrorCode::kBadMagic, "Welcome.reserved", 7);
    const auto n = load_le<std::uint32_t>(bytes.data() + 8);
    if (n > kWelcomeTextMax) return fail(ErrorCode::kFieldOutOfRange, "Welcome.text_length", 8);
    if (bytes.size() != kWelcomeHeaderBytes + n) return fail(ErrorCode::kWrongLength, "Welcome.text", 12);
    Welcome w;
    w.version = bytes[4];
    w.service = static_cast<SimService>(bytes[5]);
    w.status = static_cast<WelcomeStatus>(bytes[6]);
    w.text.assign(reinterpret_cast<const char*>(bytes.data()) + kWelcomeHeaderBytes, n);
    return w;
}

WelcomeStatus check_hello(const Hello& hello, SimService served) noexcept {
    if (hello.service != served) return WelcomeStatus::kWrongService;
    if (hello.version != kSimProtocolVersion) return WelcomeStatus::kBadVersion;
    return WelcomeStatus::kOk;
}

}  // namespace emask::protocol::sim
