// The virtual light controller: a real Modbus slave (libmodbus 3.1.6)
// serving the emask light controller's register map (docs/protocol-modbus.md)
// over a pty pair in RTU mode and over loopback TCP, so that the firmware's
// unmodified ModbusLink / LightController -- or any other Modbus master,
// e.g. Debian's mbpoll -- talks to it as to the real device.
//
// It models what the real controller does on its own: validates every write
// like the device (exception 2 for an unknown address, 3 for a value out of
// range, 1 for an unsupported function), the communication watchdog (all
// enables off and device fault bit 1 when not fed in time), and a first-order
// thermal model per channel that trips a channel off with hysteresis when
// driven hard for long. Every channel's state is published to
// world.light. Faults (world.faults): modbus.timeout, modbus.crc_errors,
// modbus.exception, light.overtemp. Design and constants: docs/sim/light.md.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "emask/drivers/status.hpp"
#include "emask/protocol/modbus/register_map.hpp"
#include "emask/protocol/modbus/values.hpp"
#include "emask/sim/world.hpp"

namespace emask::sim {

// The thermal model of one LED head (docs/sim/light.md §4): first order,
//   dT/dt = (ambient + full_power_rise * power - T) / time_constant,
// power = intensity/1000 x strobe duty x fraction of time the channel's power
// line (LIGHT_ENABLE / PROJECTOR_ENABLE) was high. A channel trips off at
// trip_c and comes back (fault bit cleared, output on again if still
// enabled) once it has cooled to clear_c.
struct VirtualLightThermal {
    double ambient_c = 25.0;          // temperature of an unpowered head, degC
    double full_power_rise_c = 60.0;  // steady-state rise at power 1.0 (intensity 1000, duty 1), K
    double time_constant_s = 30.0;    // first-order time constant, s, > 0
    double trip_c = 80.0;             // over-temperature trip, degC
    double clear_c = 70.0;            // trip released at or below this, degC, < trip_c
    std::uint32_t step_ms = 10;       // integration step (fixed grid from start), 1..1000 ms
};

struct VirtualLightOptions {
    // Loopback TCP endpoint. host must be an IPv4 dotted quad; port 0 picks
    // a free port (reported by endpoints() and tcp_port()).
    bool tcp_enabled = true;
    std::string tcp_host = "127.0.0.1";
    std::uint16_t tcp_port = 0;
    // RTU over a pty. The firmware opens the pty slave, through
    // rtu_link_path (a symlink to /dev/pts/N, created; "" = none) or the
    // path written to rtu_path_file (one line, created; "" = none).
    bool rtu_enabled = true;
    std::string rtu_link_path;
    std::string rtu_path_file;
    bool print_rtu_path = true;  // print "light: modbus rtu slave tty ..." to stdout
    // Baud rate, bits/s: only sets the RTU inter-frame gap the relay uses
    // (3.5 characters); a pty has no baud rate. One of libmodbus' rates.
    int baud = 115200;
    // RTU slave address 1..247 (requests for other ids are ignored, id 0
    // broadcast writes are executed without a reply). TCP answers any unit id.
    int slave_id = 1;
    // Contents of the firmware version input register.
    protocol::modbus::FirmwareVersion firmware{1, 0};
    // The register map served (default: the emask controller's).
    protocol::modbus::RegisterMap map = protocol::modbus::default_map();
    VirtualLightThermal thermal;
    // At most this many TCP clients at once (more are accepted and closed).
    std::uint32_t max_tcp_clients = 8;
};

// What the controller saw and did, since start.
struct VirtualLightCounters {
    std::uint64_t requests = 0;           // requests addressed to us (RTU + TCP)
    std::uint64_t replies = 0;            // normal replies sent
    std::uint64_t exceptions = 0;         // exception replies sent (refusals + modbus.exception)
    std::uint64_t unanswered = 0;         // requests swallowed by modbus.timeout
    std::uint64_t crc_corrupted = 0;      // RTU replies whose CRC the relay damaged
    std::uint64_t bad_crc_requests = 0;   // RTU requests dropped for a bad CRC
    std::uint64_t tcp_connections = 0;    // TCP clients accepted
    std::uint64_t watchdog_expiries = 0;  // times the watchdog switched the lights off
    std::uint64_t overtemp_trips = 0;     // channel over-temperature trips (model only)
};

class VirtualLight {
public:
    // Opens the endpoints and starts the server and relay threads.
    // Errors: kInvalidArgument for bad options (naming the option); kIo / the
    // errno code for a pty, symlink, path file or socket that cannot be
    // made, naming it (e.g. "light: bind 127.0.0.1:1502: Address already in
    // use"); kBusy when rtu_link_path exists and is not a symlink.
    static drivers::Expected<std::unique_ptr<VirtualLight>> start(World& world,
                                                                  const VirtualLightOptions& options);
    // Stops and joins the threads, closes every fd, removes the symlink and
    // the path file.
    ~VirtualLight();
    VirtualLight(const VirtualLight&) = delete;
    VirtualLight& operator=(const VirtualLight&) = delete;

    // {"modbus-tcp", "127.0.0.1:PORT"}, {"modbus-rtu", "/dev/pts/N"},
    // {"modbus-rtu-link", PATH} (those enabled).
    std::vector<std::pair<std::string, std::string>> endpoints() const;
    std::uint16_t tcp_port() const noexcept;  // 0 when TCP is off
    std::string rtu_tty_path() const;         // "" when RTU is off
    VirtualLightCounters counters() const noexcept;

private:
    struct Impl;
    explicit VirtualLight(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace emask::sim
