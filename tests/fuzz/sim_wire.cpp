// Fuzzes every decoder of the simulator sockets (docs/protocol-sim.md): the
// first byte picks the format, the rest is one record. These records arrive
// from other processes, so no input may crash a decoder or read out of
// bounds; where an encoder exists, an accepted record must re-encode to the
// same bytes.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "emask/protocol/sim/camera_wire.hpp"
#include "emask/protocol/sim/can_wire.hpp"
#include "emask/protocol/sim/gpio_wire.hpp"
#include "emask/protocol/sim/hello.hpp"
#include "emask/protocol/sim/hid_wire.hpp"

namespace {

using namespace emask::protocol::sim;

void require(bool condition) {
    if (!condition) std::abort();
}

bool same(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    const std::span<const std::uint8_t> record(data + 1, size - 1);
    switch (data[0] % 6) {
        case 0: {
            auto h = decode_hello(record);
            if (h) require(same(encode_hello(*h), record));
            break;
        }
        case 1: {
            auto w = decode_welcome(record);
            if (w) {
                const std::string bytes = encode_welcome(*w);
                require(same(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()),
                             record));
            }
            break;
        }
        case 2: {
            auto r = decode_can_record(record);
            if (r) {
                const auto again = decode_can_record(encode_can_record(*r));
                require(again && *again == *r);
            }
            break;
        }
        case 3: (void)decode_gpio_message(record); break;
        case 4: {
            auto r = decode_hid_record(record);
            if (r && r->type == HidRecordType::kReport)
                require(r->report.size() == 64 || r->report.size() == 1024);
            break;
        }
        case 5:
            (void)peek_camera_type(record);
            (void)decode_camera_simple(record);
            (void)decode_camera_config_request(record);
            (void)decode_camera_set_exposure(record);
            (void)decode_camera_release(record);
            (void)decode_camera_info(record);
            (void)decode_camera_config_reply(record);
            (void)decode_camera_ack(record);
            (void)decode_camera_exposure_reply(record);
            (void)decode_camera_error(record);
            (void)decode_camera_frame_ready(record);
            break;
    }
    return 0;
}
