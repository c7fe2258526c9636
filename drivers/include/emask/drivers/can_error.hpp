// CAN controller error reports and the bus state they imply.
//
// SocketCAN delivers controller problems as "error frames" once a socket has
// set CAN_RAW_ERR_FILTER: can_id = CAN_ERR_FLAG | class bits, 8 data bytes
// whose meaning depends on the class (include/uapi/linux/can/error.h). Every
// CanBus backend reports them the same way (the memory bus synthesises them;
// the simcan bus models no bus errors), so the decoding here is pure and shared. The
// constants repeat the kernel uAPI values so that this header does not need
// <linux/can.h>; socketcan_bus.cpp static_asserts that they match.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace emask::drivers {

// Flags in a CAN identifier (the kernel's canid_t convention, used by every
// CanBus backend): bit 31 extended frame, bit 30 remote request, bit 29
// error frame.
inline constexpr std::uint32_t kCanEffFlag = 0x8000'0000U;
inline constexpr std::uint32_t kCanRtrFlag = 0x4000'0000U;
inline constexpr std::uint32_t kCanErrFlag = 0x2000'0000U;
inline constexpr std::uint32_t kCanSffMask = 0x0000'07FFU;
inline constexpr std::uint32_t kCanEffMask = 0x1FFF'FFFFU;

// Error classes: the low bits of an error frame's can_id.
namespace can_err {
inline constexpr std::uint32_t kTxTimeout = 0x001;    // the netdevice driver timed out a TX
inline constexpr std::uint32_t kLostArb = 0x002;      // lost arbitration; bit in data[0]
inline constexpr std::uint32_t kController = 0x004;   // controller state; detail in data[1]
inline constexpr std::uint32_t kProtocol = 0x008;     // protocol violation; data[2] type, data[3] location
inline constexpr std::uint32_t kTransceiver = 0x010;  // transceiver status in data[4]
inline constexpr std::uint32_t kNoAck = 0x020;        // no ACK on transmission (no other node?)
inline constexpr std::uint32_t kBusOff = 0x040;       // the controller went bus-off
inline constexpr std::uint32_t kBusError = 0x080;     // bus error (can flood; not subscribed by default)
inline constexpr std::uint32_t kRestarted = 0x100;    // the controller restarted after bus-off
inline constexpr std::uint32_t kCounters = 0x200;     // data[6]/data[7] hold TX/RX error counters
inline constexpr std::uint32_t kAllClasses = 0x1FFF'FFFFU;

// data[1] detail of kController.
inline constexpr std::uint8_t kCtrlRxOverflow = 0x01;
inline constexpr std::uint8_t kCtrlTxOverflow = 0x02;
inline constexpr std::uint8_t kCtrlRxWarning = 0x04;
inline constexpr std::uint8_t kCtrlTxWarning = 0x08;
inline constexpr std::uint8_t kCtrlRxPassive = 0x10;
inline constexpr std::uint8_t kCtrlTxPassive = 0x20;
inline constexpr std::uint8_t kCtrlActive = 0x40;  // recovered to error-active (newer kernels)
}  // namespace can_err

// The controller's fault-confinement state as far as error frames tell it.
enum class CanBusState : std::uint8_t {
    kErrorActive = 0,  // normal
    kErrorWarning,     // an error counter reached 96
    kErrorPassive,     // an error counter reached 128: the node may no longer flag errors
    kBusOff,           // TEC > 255: the node is off the bus until restarted
};

const char* to_string(CanBusState state) noexcept;

// One decoded error frame.
struct CanError {
    std::uint32_t classes = 0;              // can_err::k* class bits
    std::uint8_t lost_arbitration_bit = 0;  // data[0]
    std::uint8_t controller = 0;            // data[1], can_err::kCtrl* bits
    std::uint8_t protocol_type = 0;         // data[2]
    std::uint8_t protocol_location = 0;     // data[3]
    std::uint8_t transceiver = 0;           // data[4]
    std::uint8_t tx_error_count = 0;        // data[6], valid when has(kCounters)
    std::uint8_t rx_error_count = 0;        // data[7], valid when has(kCounters)

    bool has(std::uint32_t cls) const noexcept { return (classes & cls) != 0; }
    bool bus_off() const noexcept { return has(can_err::kBusOff); }
    bool no_ack() const noexcept { return has(can_err::kNoAck); }
    bool tx_timeout() const noexcept { return has(can_err::kTxTimeout); }
    bool restarted() const noexcept { return has(can_err::kRestarted); }
    bool error_passive() const noexcept {
        return has(can_err::kController) &&
               (controller & (can_err::kCtrlRxPassive | can_err::kCtrlTxPassive)) != 0;
    }
    bool error_warning() const noexcept {
        return has(can_err::kController) &&
               (controller & (can_err::kCtrlRxWarning | can_err::kCtrlTxWarning)) != 0;
    }
    bool back_to_active() const noexcept {
        return has(can_err::kController) && (controller & can_err::kCtrlActive) != 0;
    }
    bool overflow() const noexcept {
        return has(can_err::kController) &&
               (controller & (can_err::kCtrlRxOverflow | can_err::kCtrlTxOverflow)) != 0;
    }
};

// Decodes an error frame. Returns nullopt when `can_id` lacks kCanErrFlag (a
// data frame). Never reads past `data`: bytes the frame does not carry read
// as 0 (the kernel always sends 8; a short frame from a simulator still
// yields its class bits, which live in the id).
std::optional<CanError> decode_can_error(std::uint32_t can_id, std::span<const std::uint8_t> data) noexcept;

// Builds the 8 data bytes of an error frame (for the simulated backends).
// Returns can_id (kCanErrFlag | classes).
std::uint32_t encode_can_error(const CanError& error, std::span<std::uint8_t, 8> data) noexcept;

// The state after `error`, starting from `state`. Bus-off is left only by a
// restart (kRestarted) or an explicit return to error-active; a controller
// report names the most severe level it carries.
CanBusState next_can_bus_state(CanBusState state, const CanError& error) noexcept;

// One line for a log or `emask-hw can dump`, e.g.
// "bus-off", "controller: tx-passive", "no-ack, tx-error-count=128".
std::string describe(const CanError& error);

}  // namespace emask::drivers
