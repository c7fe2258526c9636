// A deliberately misbehaving host end of the simulated USB-HID link: it
// speaks the hidsock records of docs/sim/hid.md §2 by hand, so that it can
// send what HidEndpoint refuses to send — reports of the wrong length, records
// longer than any record — and see what the link does with them (§2, §3.3,
// §3.6: a report that is not the link's N is not delivered; a record that
// does not decode disconnects the end that sent it).
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::e2e {

// What arrived while reading (read_for).
struct RawHidSeen {
    bool closed = false;                             // the hub hung up (end of file)
    std::vector<std::vector<std::uint8_t>> reports;  // input reports (N bytes each)
    int collected = 0;                               // our OUT report was taken by the bus
    int links = 0;                                   // link records
    int other = 0;
};

class RawHidHost {
public:
    // Connects to the hub at `socket_path` as the host end: Hello, Welcome,
    // the link record (must be `up`). Errors: kIo (socket), kNotFound (link
    // not up, the Welcome's or the hub's reason), kProtocol (a record that
    // does not decode).
    static drivers::Expected<RawHidHost> connect(const std::string& socket_path);

    RawHidHost(RawHidHost&& other) noexcept;
    RawHidHost& operator=(RawHidHost&&) = delete;
    RawHidHost(const RawHidHost&) = delete;
    ~RawHidHost();

    std::size_t report_bytes() const noexcept { return report_bytes_; }  // the link's N
    std::uint32_t generation() const noexcept { return generation_; }

    // One report record (type 0x02, this end's generation) carrying `report`
    // as given, whatever its length. Errors: kDisconnected, kIo.
    drivers::Status send_report(std::span<const std::uint8_t> report);
    // Any bytes as one message on the socket.
    drivers::Status send_message(std::span<const std::uint8_t> bytes);
    // Reads every record for `how_long` (answering each input report with a
    // `read`, as a host program that reads would); stops early once closed.
    RawHidSeen read_for(std::chrono::milliseconds how_long);

private:
    RawHidHost() = default;
    int fd_ = -1;
    std::size_t report_bytes_ = 0;
    std::uint32_t generation_ = 0;
};

}  // namespace emask::e2e
