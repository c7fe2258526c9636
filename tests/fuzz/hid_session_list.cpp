// libFuzzer target: decode_session_list (list-sessions Reply payload).
// Every accepted input must re-encode to exactly the same bytes
// (docs/protocol.md §1.3); anything else aborts so libFuzzer reports it.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "emask/protocol/hid/reply_payloads.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace emask::protocol;
    const ByteSpan input(data, size);
    auto decoded = hid::decode_session_list(input);
    if (!decoded.ok()) return 0;
    std::array<std::uint8_t, hid::kMaxReplyPayloadBytes> buffer{};
    auto written = encode(*decoded, MutableByteSpan(buffer));
    if (!written.ok() || *written != size || !std::equal(input.begin(), input.end(), buffer.begin()))
        std::abort();
    return 0;
}
