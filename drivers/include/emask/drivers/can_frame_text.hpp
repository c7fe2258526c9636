// CAN frames as text, in the syntax of can-utils' cansend and candump -L:
//
//   123#DEADBEEF      11-bit id (exactly 3 hex digits), 0..8 data bytes
//   1F334455#1122     29-bit id (exactly 8 hex digits)
//   123#DE.AD.BE.EF   '.' may separate bytes
//   123#R  123#R3     remote frame, optional length digit 0..8
//
// CAN FD ("##") and the DLC-above-8 suffix ("_D") are not supported.
#pragma once

#include <string>
#include <string_view>

#include "emask/drivers/can_bus.hpp"

namespace emask::drivers {

// Parses one frame. Errors: kInvalidArgument naming what is wrong (id
// length or value, an odd number of hex digits, more than 8 bytes, CAN FD).
Expected<CanFrame> parse_can_frame_text(std::string_view text);

// "123#DEADBEEF" (error frames print their id and 8 bytes the same way).
std::string format_can_frame_text(const CanFrame& frame);

// One candump -L style line: "(SECONDS.MICROS) IFACE ID#DATA", plus
// "  ERROR: <describe()>" for an error frame and "  (own)" for our own frame.
std::string format_can_log_line(const CanRx& rx, std::string_view interface);

}  // namespace emask::drivers
