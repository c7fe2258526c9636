// Fuzzes the light controller's register map: a random map through
// validate(), and for valid maps the plans (which must apply cleanly on the
// server side), block decodes of random words, and request PDUs (accepted
// ones re-encode byte for byte and go through apply_write / check_read).
//
// Input layout: 26 fields x 3 bytes (lo, hi, flags: flags bit 7 = 16-bit
// address lo | hi << 8, plus 0x10000 if bit 0; else lo % 32 to provoke
// overlaps), then 11 bytes of channel settings, then one length byte and a
// request PDU, then words for the block decodes.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "emask/protocol/modbus/register_map.hpp"
#include "emask/protocol/modbus/requests.hpp"

namespace {

using namespace emask::protocol;
using namespace emask::protocol::modbus;

void require(bool condition) {
    if (!condition) std::abort();
}

class Input {
public:
    Input(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
    std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
    std::uint16_t word() { return static_cast<std::uint16_t>(byte() | (byte() << 8)); }
    ByteSpan take(std::size_t n) {
        n = std::min(n, size_ - std::min(pos_, size_));
        ByteSpan s(data_ + std::min(pos_, size_), n);
        pos_ += n;
        return s;
    }
    std::size_t left() const { return size_ > pos_ ? size_ - pos_ : 0; }

private:
    const std::uint8_t* data_;
    std::size_t size_;
    std::size_t pos_ = 0;
};

std::uint32_t address(Input& in) {
    const std::uint8_t lo = in.byte();
    const std::uint8_t hi = in.byte();
    const std::uint8_t flags = in.byte();
    if (flags & 0x80) return static_cast<std::uint32_t>(lo | (hi << 8)) + ((flags & 1) ? 0x10000U : 0U);
    return lo % 32U;
}

RegisterMap read_map(Input& in) {
    RegisterMap m;
    for (ChannelAddresses& a : m.channels) {
        a.enable = address(in);
        a.intensity_permille = address(in);
        a.strobe_mode = address(in);
        a.strobe_width_us = address(in);
        a.max_duty_permille = address(in);
        a.temperature_0p1c = address(in);
        a.fault_flags = address(in);
    }
    m.watchdog_timeout_ms = address(in);
    m.watchdog_feed = address(in);
    m.device_id = address(in);
    m.firmware_version = address(in);
    m.device_fault_flags = address(in);
    return m;
}

void fuzz_plans(const RegisterMap& map, Input& in) {
    const auto channel = static_cast<LightChannel>(in.byte() % kLightChannelCount);
    ChannelSettings s;
    s.enabled = in.byte() & 1;
    s.intensity_permille = in.word();
    s.strobe_mode = static_cast<StrobeMode>(in.byte() % 4);
    s.strobe_width_us = static_cast<std::uint32_t>(in.word()) | (static_cast<std::uint32_t>(in.word()) << 16);
    s.max_duty_permille = in.word();
    const bool in_range = s.intensity_permille <= 1000 && s.max_duty_permille <= 1000 &&
                          static_cast<unsigned>(s.strobe_mode) <= 2 && s.strobe_width_us >= 1 &&
                          s.strobe_width_us <= 1'000'000;
    auto plan = plan_channel_write(map, channel, s);
    require(plan.ok() == in_range);
    if (plan) {
        ControllerSettings server;
        for (const ModbusWrite& w : plan->view()) {
            auto next = apply_write(map, server, w.function, w.address, w.view());
            require(next.ok());
            server = *next;
        }
        require(server.channel(channel) == s);
    }
    for (auto reads : {plan_status_read(map), plan_settings_read(map)}) {
        require(reads.ok());
        for (const ModbusRead& r : reads->view())
            require(check_read(map, r.function, r.address, r.count).ok());
    }
    require(plan_all_off(map).ok());
    require(plan_watchdog_feed(map, in.word()).ok());
}

void fuzz_pdu(const RegisterMap& map, Input& in) {
    const ByteSpan pdu = in.take(in.byte());
    std::array<std::uint16_t, kMaxWriteBits> values{};
    if (auto w = decode_write_pdu(pdu, values)) {
        std::array<std::uint8_t, 260> out{};
        auto n = encode_write_pdu(w->function, w->address,
                                  std::span<const std::uint16_t>(values.data(), w->count), out);
        require(n.ok() && *n == pdu.size() && std::equal(pdu.begin(), pdu.end(), out.begin()));
        auto applied = apply_write(map, ControllerSettings{}, w->function, w->address,
                                   std::span<const std::uint16_t>(values.data(), w->count));
        if (!applied) (void)exception_for(applied.error());
    }
    if (auto r = decode_read_pdu(pdu)) {
        std::array<std::uint8_t, 5> out{};
        auto n = encode_read_pdu(*r, out);
        require(n.ok() && *n == pdu.size() && std::equal(pdu.begin(), pdu.end(), out.begin()));
        (void)check_read(map, r->function, r->address, r->count);
    }
}

void fuzz_blocks(const RegisterMap& map, Input& in) {
    std::array<std::uint16_t, 64> words{};
    const std::size_t n = std::min(words.size(), in.left() / 2);
    for (std::size_t i = 0; i < n; ++i) words[i] = in.word();
    const std::size_t half = n / 2;
    const RegisterBlock blocks[] = {
        {ModbusTable::kInputRegister, static_cast<std::uint16_t>(map.device_id), {words.data(), half}},
        {ModbusTable::kHoldingRegister,
         static_cast<std::uint16_t>(map.watchdog_timeout_ms),
         {words.data() + half, n - half}},
        {ModbusTable::kCoil, 0, {words.data(), n}},
    };
    if (auto status = decode_status(map, blocks)) {
        auto image = encode_status(map, *status);
        require(image.ok());
    }
    if (auto settings = decode_settings(map, blocks)) {
        auto image = encode_settings(map, *settings);
        require(image.ok());
        for (const RegisterValue& v : *image) {
            const RegisterBlock* b = nullptr;
            for (const RegisterBlock& c : blocks) {
                if (c.table == v.table && v.address >= c.address &&
                    static_cast<std::size_t>(v.address - c.address) < c.values.size()) {
                    b = &c;
                    break;
                }
            }
            require(b != nullptr && b->values[v.address - b->address] == v.value);
        }
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    Input in(data, size);
    const RegisterMap map = read_map(in);
    auto valid = validate(map);
    if (!valid) {
        // Every operation on an invalid map refuses with the same error.
        require(valid.error().field != nullptr);
        require(!plan_status_read(map).ok());
        require(!apply_write(map, ControllerSettings{}, ModbusFunction::kWriteSingleCoil, 0, {}).ok());
        return 0;
    }
    const RegisterFields fields = register_fields(map);
    for (const RegisterField& f : fields) require(f.address + f.width - 1U <= 0xFFFFU);
    fuzz_plans(map, in);
    fuzz_pdu(map, in);
    fuzz_blocks(map, in);
    return 0;
}
