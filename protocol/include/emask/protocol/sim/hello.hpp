// The handshake every simulator socket starts with (docs/protocol-sim.md §1).
//
// All simulator sockets (simcan, simgpio, simcam, hidsock) are Unix-domain
// SOCK_SEQPACKET sockets: one message is one record, boundaries are kept, and
// a closed peer reads as end-of-file. The first message on a new connection
// is the client's Hello; the server answers with a Welcome before anything
// else. A client that connects to the wrong kind of socket, or to a server of
// another protocol version, gets a Welcome that says so, and the server
// closes the connection. That turns a wrong path in a board file into one
// clear error instead of garbage.
//
// Hello   (12 bytes): "EMSM" | version u8 | service u8 | role u8 | 0 u8 | 0 u32
// Welcome (12 + n):   "EMSW" | version u8 | service u8 | status u8 | 0 u8 |
//                     n u32 | n bytes of UTF-8 text (the reason, n <= 240)
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "emask/protocol/error.hpp"

namespace emask::protocol::sim {

inline constexpr std::uint8_t kSimProtocolVersion = 1;

enum class SimService : std::uint8_t {
    kCan = 1,     // simcan: the userspace CAN bus
    kGpio = 2,    // simgpio: the virtual GPIO chip
    kCamera = 3,  // simcam: the virtual camera
    kHid = 4,     // hidsock: the virtual USB-HID link
};
const char* to_string(SimService service) noexcept;  // "simcan", "simgpio", "simcam", "hidsock"

enum class SimRole : std::uint8_t {
    kPeer = 0,    // an ordinary participant (CAN node, GPIO user, camera user)
    kDevice = 1,  // hidsock: the appliance end
    kHost = 2,    // hidsock: the computer end
};
const char* to_string(SimRole role) noexcept;  // "peer", "device", "host"

enum class WelcomeStatus : std::uint8_t {
    kOk = 0,
    kWrongService = 1,  // this socket serves another service
    kBadVersion = 2,    // another protocol version
    kRoleTaken = 3,     // e.g. a second hidsock device end
    kRefused = 4,       // any other reason (in the text)
};
const char* to_string(WelcomeStatus status) noexcept;

struct Hello {
    std::uint8_t version = kSimProtocolVersion;
    SimService service = SimService::kCan;
    SimRole role = SimRole::kPeer;
};

inline constexpr std::size_t kHelloBytes = 12;
inline constexpr std::size_t kWelcomeHeaderBytes = 12;
inline constexpr std::size_t kWelcomeTextMax = 240;
inline constexpr std::size_t kWelcomeMaxBytes = kWelcomeHeaderBytes + kWelcomeTextMax;

struct Welcome {
    std::uint8_t version = kSimProtocolVersion;
    SimService service = SimService::kCan;
    WelcomeStatus status = WelcomeStatus::kOk;
    std::string text;  // empty when kOk; truncated to kWelcomeTextMax when encoded
};

std::array<std::uint8_t, kHelloBytes> encode_hello(const Hello& hello) noexcept;
// Errors: kWrongLength; kBadMagic (magic or reserved bytes); kFieldOutOfRange
// (unknown service or role). A version other than ours is *not* an error here:
// the server answers it with kBadVersion.
Result<Hello> decode_hello(std::span<const std::uint8_t> bytes) noexcept;

// Returns the bytes (12 + text length, text cut at kWelcomeTextMax).
std::string encode_welcome(const Welcome& welcome);
// Errors: kWrongLength (short, or n disagrees with the length); kBadMagic;
// kFieldOutOfRange (unknown service or status, n > kWelcomeTextMax).
Result<Welcome> decode_welcome(std::span<const std::uint8_t> bytes);

// What the server decides for a Hello arriving on a socket of `served`.
WelcomeStatus check_hello(const Hello& hello, SimService served) noexcept;

}  // namespace emask::protocol::sim
