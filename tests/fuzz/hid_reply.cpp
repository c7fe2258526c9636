// libFuzzer target: decode_reply (HID report 0x03).
// Every accepted input must re-encode to exactly the same bytes
// (docs/protocol.md §1.3); anything else aborts so libFuzzer reports it.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "emask/protocol/hid/reply.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace emask::protocol;
    const ByteSpan input(data, size);
    auto decoded = hid::decode_reply(input);
    if (!decoded.ok()) return 0;
    std::array<std::uint8_t, 1024> buffer{};
    if (size > buffer.size()) std::abort();  // only 64 or 1024 can be accepted
    const MutableByteSpan out(buffer.data(), size);
    auto written = encode(*decoded, out);
    if (!written.ok() || *written != size || !std::equal(out.begin(), out.end(), input.begin())) std::abort();
    return 0;
}
