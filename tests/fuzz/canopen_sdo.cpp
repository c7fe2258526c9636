// Drives an SdoClient and an SdoServer through one transfer chosen by the
// input, with the rest of the input deciding, frame by frame, whether the
// real frame is delivered, dropped, corrupted, replaced by an invented one,
// or a timeout fires. Nothing may crash, write outside the caller's buffers
// (canaries), or report a size larger than the buffer; an undisturbed
// transfer must complete with the right value.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>

#include "emask/protocol/canopen/sdo_client.hpp"
#include "emask/protocol/canopen/sdo_server.hpp"

namespace {

using namespace emask::protocol;
using namespace emask::protocol::canopen;

void require(bool condition) {
    if (!condition) std::abort();
}

constexpr std::uint8_t kCanary = 0xA5;
constexpr std::size_t kMaxValue = 96;

class Input {
public:
    Input(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
    bool empty() const { return pos_ >= size_; }
    std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }

private:
    const std::uint8_t* data_;
    std::size_t size_;
    std::size_t pos_ = 0;
};

// One object of up to kMaxValue bytes at 0x2000:01, a read-only one at
// 0x6041:00; fixed storage, no allocation.
class FixedDictionary : public ObjectDictionary {
public:
    std::array<std::uint8_t, kMaxValue> value{};
    std::size_t size = 0;

    SdoAbortCode read(std::uint16_t index, std::uint8_t sub, MutableByteSpan out,
                      std::size_t& out_size) override {
        if (index == 0x6041 && sub == 0) {
            if (out.size() < 2) return SdoAbortCode::kOutOfMemory;
            out[0] = 0x37;
            out[1] = 0x06;
            out_size = 2;
            return SdoAbortCode::kNone;
        }
        if (index != 0x2000 || sub != 1) return SdoAbortCode::kObjectDoesNotExist;
        if (size > out.size()) return SdoAbortCode::kOutOfMemory;
        std::copy_n(value.begin(), size, out.begin());
        out_size = size;
        return SdoAbortCode::kNone;
    }

    SdoAbortCode write(std::uint16_t index, std::uint8_t sub, ByteSpan data) override {
        if (index == 0x6041) return SdoAbortCode::kReadOnly;
        if (index != 0x2000 || sub != 1) return SdoAbortCode::kObjectDoesNotExist;
        if (data.size() > value.size()) return SdoAbortCode::kLengthTooHigh;
        std::copy(data.begin(), data.end(), value.begin());
        size = data.size();
        return SdoAbortCode::kNone;
    }
};

CanFrame invent(Input& in, std::uint32_t id) {
    CanFrame f;
    f.can_id = (in.byte() & 0x80) ? id ^ in.byte() : id;
    f.len = static_cast<std::uint8_t>(in.byte() & 0x0F);
    for (auto& b : f.data) b = in.byte();
    return f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    Input in(data, size);
    const std::uint8_t setup = in.byte();
    const bool upload = setup & 1;
    const bool other_object = setup & 2;
    const std::size_t value_size = 1 + in.byte() % kMaxValue;
    const std::size_t client_capacity = 1 + in.byte() % (kMaxValue + 8);
    const std::size_t server_capacity = in.byte() % (kMaxValue + 8);

    FixedDictionary dictionary;
    std::array<std::uint8_t, kMaxValue> value{};
    for (std::size_t i = 0; i < value_size; ++i) value[i] = static_cast<std::uint8_t>(i * 7 + setup);
    if (upload) {
        std::copy_n(value.begin(), value_size, dictionary.value.begin());
        dictionary.size = value_size;
    }

    // Buffers with canaries past the part handed out.
    std::array<std::uint8_t, kMaxValue + 8 + 16> server_memory{};
    std::array<std::uint8_t, kMaxValue + 8 + 16> client_memory{};
    server_memory.fill(kCanary);
    client_memory.fill(kCanary);
    SdoServer server(5, dictionary, MutableByteSpan(server_memory.data(), server_capacity));
    SdoClient client(5);
    const std::uint16_t index = other_object ? 0x6041 : 0x2000;
    const std::uint8_t sub = other_object ? 0 : 1;
    auto first = upload
                     ? client.start_upload(index, sub, MutableByteSpan(client_memory.data(), client_capacity))
                     : client.start_download(index, sub, ByteSpan(value.data(), value_size));
    require(first.ok());

    std::optional<CanFrame> to_server = *first;
    std::optional<CanFrame> to_client;
    bool disturbed = false;
    std::optional<SdoStep> final_step;
    for (int step = 0; step < 200 && !final_step; ++step) {
        const std::uint8_t op = in.empty() ? 0 : in.byte();
        switch (op % 8) {
            case 0:
            case 1:
            case 2:  // deliver whatever is in flight
                if (to_server) {
                    to_client = server.on_frame(*to_server);
                    to_server.reset();
                } else if (to_client) {
                    SdoStep s = client.on_frame(*to_client);
                    to_client.reset();
                    if (s.status == SdoStatus::kSend) to_server = s.frame;
                    if (s.status == SdoStatus::kDone || s.status == SdoStatus::kAborted) final_step = s;
                } else {
                    final_step = SdoStep{};  // nothing in flight: stalled
                }
                break;
            case 3:  // corrupt one bit of the frame in flight
                disturbed = true;
                if (CanFrame* f = to_server ? &*to_server : (to_client ? &*to_client : nullptr)) {
                    const std::uint8_t at = in.byte();
                    if (at & 0x80) {
                        f->len = static_cast<std::uint8_t>(f->len ^ (1U << (at & 3)));
                    } else {
                        f->data[at % 8] = static_cast<std::uint8_t>(f->data[at % 8] ^ (1U << (at >> 3 & 7)));
                    }
                }
                break;
            case 4:  // drop it
                disturbed = true;
                to_server.reset();
                to_client.reset();
                break;
            case 5: {  // invent a reply for the client
                disturbed = true;
                SdoStep s = client.on_frame(invent(in, 0x585));
                if (s.status == SdoStatus::kSend) to_server = s.frame;
                if (s.status == SdoStatus::kDone || s.status == SdoStatus::kAborted) final_step = s;
                break;
            }
            case 6: {  // invent a request for the server
                disturbed = true;
                auto reply = server.on_frame(invent(in, 0x605));
                if (reply && !to_client) to_client = reply;
                break;
            }
            default: {  // timeouts
                disturbed = true;
                if (in.byte() & 1) {
                    SdoStep s = client.on_timeout();
                    if (s.status == SdoStatus::kAborted) {
                        final_step = s;
                        require(s.frame.has_value() && s.abort_code == SdoAbortCode::kTimeout);
                        (void)server.on_frame(*s.frame);
                        require(!server.busy());
                    }
                } else if (auto abort = server.on_timeout()) {
                    to_client = abort;
                    to_server.reset();
                }
                break;
            }
        }
    }

    // Nothing outside the buffers was touched.
    for (std::size_t i = server_capacity; i < server_memory.size(); ++i) require(server_memory[i] == kCanary);
    for (std::size_t i = client_capacity; i < client_memory.size(); ++i) require(client_memory[i] == kCanary);

    if (final_step && final_step->status == SdoStatus::kDone && upload)
        require(final_step->size <= client_capacity);
    if (final_step && final_step->status != SdoStatus::kIgnored) require(!client.busy());

    // An undisturbed transfer that fits every buffer must succeed exactly.
    if (!disturbed && final_step && !other_object && value_size <= server_capacity &&
        (!upload || value_size <= client_capacity)) {
        require(final_step->status == SdoStatus::kDone);
        if (upload) {
            require(final_step->size == value_size);
            require(std::equal(value.begin(), value.begin() + static_cast<std::ptrdiff_t>(value_size),
                               client_memory.begin()));
        } else {
            require(dictionary.size == value_size);
            require(std::equal(value.begin(), value.begin() + static_cast<std::ptrdiff_t>(value_size),
                               dictionary.value.begin()));
        }
    }
    return 0;
}
