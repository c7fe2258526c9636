// Everything of the USB-HID wire format (docs/protocol.md §1).
#pragma once

#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/blob_receiver.hpp"
#include "emask/protocol/hid/capacity.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/command.hpp"
#include "emask/protocol/hid/coordinates.hpp"
#include "emask/protocol/hid/descriptor.hpp"
#include "emask/protocol/hid/fixed_string.hpp"
#include "emask/protocol/hid/frame_assembler.hpp"
#include "emask/protocol/hid/input_report.hpp"
#include "emask/protocol/hid/opcode.hpp"
#include "emask/protocol/hid/reply.hpp"
#include "emask/protocol/hid/reply_payloads.hpp"
#include "emask/protocol/hid/report.hpp"
#include "emask/protocol/hid/status.hpp"
