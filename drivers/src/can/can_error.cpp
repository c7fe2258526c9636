#include "emask/drivers/can_error.hpp"

#include <cstdio>

namespace emask::drivers {

const char* to_string(CanBusState state) noexcept {
    switch (state) {
        case CanBusState::kErrorActive: return "error-active";
        case CanBusState::kErrorWarning: return "error-warning";
        case CanBusState::kErrorPassive: return "error-passive";
        case CanBusState::kBusOff: return "bus-off";
    }
    return "unknown";
}

std::optional<CanError> decode_can_error(std::uint32_t can_id, std::span<const std::uint8_t> data) noexcept {
    if ((can_id & kCanErrFlag) == 0) return std::nullopt;
    const auto byte = [&](std::size_t i) -> std::uint8_t { return i < data.size() ? data[i] : 0; };
    CanError e;
    e.classes = can_id & can_err::kAllClasses;
    e.lost_arbitration_bit = byte(0);
    e.controller = byte(1);
    e.protocol_type = byte(2);
    e.protocol_location = byte(3);
    e.transceiver = byte(4);
    e.tx_error_count = byte(6);
    e.rx_error_count = byte(7);
    return e;
}

std::uint32_t encode_can_error(const CanError& error, std::span<std::uint8_t, 8> data) noexcept {
    data[0] = error.lost_arbitration_bit;
    data[1] = error.controller;
    data[2] = error.protocol_type;
    data[3] = error.protocol_location;
    data[4] = error.transceiver;
    data[5] = 0;
    data[6] = error.tx_error_count;
    data[7] = error.rx_error_count;
    return kCanErrFlag | (error.classes & can_err::kAllClasses);
}

CanBusState next_can_bus_state(CanBusState state, const CanError& error) noexcept {
    if (error.bus_off()) return CanBusState::kBusOff;
    if (error.restarted() || error.back_to_active()) return CanBusState::kErrorActive;
    // While bus-off the controller takes no part in traffic; only a restart
    // (above) brings it back, whatever else is reported meanwhile.
    if (state == CanBusState::kBusOff) return state;
    if (error.error_passive()) return CanBusState::kErrorPassive;
    if (error.error_warning()) return CanBusState::kErrorWarning;
    return state;
}

std::string describe(const CanError& error) {
    std::string out;
    const auto add = [&out](const char* s) {
        if (!out.empty()) out += ", ";
        out += s;
    };
    if (error.bus_off()) add("bus-off");
    if (error.restarted()) add("restarted");
    if (error.tx_timeout()) add("tx-timeout");
    if (error.no_ack()) add("no-ack");
    if (error.has(can_err::kLostArb)) add("lost-arbitration");
    if (error.has(can_err::kController)) {
        std::string c = "controller:";
        const auto bit = [&](std::uint8_t mask, const char* name) {
            if (error.controller & mask) {
                c += ' ';
                c += name;
            }
        };
        bit(can_err::kCtrlRxOverflow, "rx-overflow");
        bit(can_err::kCtrlTxOverflow, "tx-overflow");
        bit(can_err::kCtrlRxWarning, "rx-warning");
        bit(can_err::kCtrlTxWarning, "tx-warning");
        bit(can_err::kCtrlRxPassive, "rx-passive");
        bit(can_err::kCtrlTxPassive, "tx-passive");
        bit(can_err::kCtrlActive, "active");
        if (error.controller == 0) c += " unspecified";
        add(c.c_str());
    }
    char buf[64];
    if (error.has(can_err::kProtocol)) {
        std::snprintf(buf, sizeof buf, "protocol-violation type=0x%02x location=0x%02x", error.protocol_type,
                      error.protocol_location);
        add(buf);
    }
    if (error.has(can_err::kTransceiver)) {
        std::snprintf(buf, sizeof buf, "transceiver=0x%02x", error.transceiver);
        add(buf);
    }
    if (error.has(can_err::kBusError)) add("bus-error");
    if (error.has(can_err::kCounters)) {
        std::snprintf(buf, sizeof buf, "tx-error-count=%u rx-error-count=%u", error.tx_error_count,
                      error.rx_error_count);
        add(buf);
    }
    if (out.empty()) add("unspecified error");
    return out;
}

}  // namespace emask::drivers
