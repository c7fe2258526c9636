// Internal: names used in the client's messages.
#pragma once

#include <string>

#include "emask/protocol/hid/opcode.hpp"

namespace emask::host::device {

// "get-info", or "unknown (0x7f)" for a byte that is no opcode.
std::string opcode_text(protocol::hid::Opcode opcode);

}  // namespace emask::host::device
