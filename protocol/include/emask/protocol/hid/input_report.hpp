// Dispatch for the host: decode whichever input report arrived.
#pragma once

#include <cstddef>
#include <variant>

#include "emask/protocol/bytes.hpp"
#include "emask/protocol/error.hpp"
#include "emask/protocol/hid/blob_chunk.hpp"
#include "emask/protocol/hid/centroid_frame.hpp"
#include "emask/protocol/hid/reply.hpp"
#include "emask/protocol/hid/status.hpp"

namespace emask::protocol::hid {

using InputReport = std::variant<CentroidFrame, Status, Reply, BlobChunk>;

// Errors: as peek_report_id(); kUnknownReport ("Report.id") for the Command
// id (an output report); otherwise the errors of the matching decoder.
Result<InputReport> decode_input_report(ByteSpan report);

// Errors: as the encoder of the alternative held.
Result<std::size_t> encode(const InputReport& report, MutableByteSpan out);

}  // namespace emask::protocol::hid
