// Modbus request PDUs (big-endian fields, unlike the rest of emask).
#include <optional>

#include "emask/protocol/modbus/requests.hpp"

namespace emask::protocol::modbus {
namespace {

constexpr std::uint16_t kCoilOn = 0xFF00;
constexpr std::uint16_t kCoilOff = 0x0000;

std::uint16_t load_be16(ByteSpan p, std::size_t at) noexcept {
    return static_cast<std::uint16_t>((p[at] << 8) | p[at + 1]);
}

void store_be16(MutableByteSpan p, std::size_t at, std::uint16_t v) noexcept {
    p[at] = static_cast<std::uint8_t>(v >> 8);
    p[at + 1] = static_cast<std::uint8_t>(v);
}

struct Limits {
    bool bits;
    std::size_t max;
};

std::optional<Limits> read_limits(ModbusFunction f) noexcept {
    switch (f) {
        case ModbusFunction::kReadCoils:
        case ModbusFunction::kReadDiscreteInputs: return Limits{true, kMaxReadBits};
        case ModbusFunction::kReadHoldingRegisters:
        case ModbusFunction::kReadInputRegisters: return Limits{false, kMaxReadRegisters};
        default: return std::nullopt;
    }
}

bool range_fits(std::uint16_t address, std::size_t count) noexcept { return address + count - 1U <= 0xFFFFU; }

}  // namespace

Result<ReadRequest> decode_read_pdu(ByteSpan pdu) noexcept {
    if (pdu.size() != 5) return fail(ErrorCode::kWrongLength, "ModbusPdu", 0);
    const auto function = static_cast<ModbusFunction>(pdu[0]);
    const auto limits = read_limits(function);
    if (!limits) return fail(ErrorCode::kUnknownOpcode, "ModbusPdu.function", 0);
    ReadRequest r{function, load_be16(pdu, 1), load_be16(pdu, 3)};
    if (r.count == 0 || r.count > limits->max) return fail(ErrorCode::kWrongLength, "ModbusPdu.quantity", 3);
    if (!range_fits(r.address, r.count)) return fail(ErrorCode::kInconsistent, "ModbusPdu.address", 1);
    return r;
}

Result<std::size_t> encode_read_pdu(const ReadRequest& request, MutableByteSpan out) noexcept {
    const auto limits = read_limits(request.function);
    if (!limits) return fail(ErrorCode::kUnknownOpcode, "ModbusPdu.function", 0);
    if (request.count == 0 || request.count > limits->max) {
        return fail(ErrorCode::kWrongLength, "ModbusPdu.quantity", 3);
    }
    if (!range_fits(request.address, request.count))
        return fail(ErrorCode::kInconsistent, "ModbusPdu.address", 1);
    if (out.size() < 5) return fail(ErrorCode::kWrongLength, "ModbusPdu.out", 0);
    out[0] = static_cast<std::uint8_t>(request.function);
    store_be16(out, 1, request.address);
    store_be16(out, 3, request.count);
    return std::size_t{5};
}

Result<WriteRequest> decode_write_pdu(ByteSpan pdu, std::span<std::uint16_t> values) noexcept {
    if (pdu.empty()) return fail(ErrorCode::kWrongLength, "ModbusPdu", 0);
    WriteRequest r;
    r.function = static_cast<ModbusFunction>(pdu[0]);
    switch (r.function) {
        case ModbusFunction::kWriteSingleCoil:
        case ModbusFunction::kWriteSingleRegister: {
            if (pdu.size() != 5)
                return fail(ErrorCode::kWrongLength, "ModbusPdu", pdu.size() < 5 ? pdu.size() : 5);
            if (values.empty()) return fail(ErrorCode::kWrongLength, "ModbusPdu.quantity", 3);
            r.address = load_be16(pdu, 1);
            r.count = 1;
            const std::uint16_t v = load_be16(pdu, 3);
            if (r.function == ModbusFunction::kWriteSingleCoil) {
                if (v != kCoilOn && v != kCoilOff)
                    return fail(ErrorCode::kFieldOutOfRange, "ModbusPdu.coil_value", 3);
                values[0] = v == kCoilOn ? 1 : 0;
            } else {
                values[0] = v;
            }
            return r;
        }
        case ModbusFunction::kWriteMultipleCoils:
        case ModbusFunction::kWriteMultipleRegisters: {
            if (pdu.size() < 6) return fail(ErrorCode::kWrongLength, "ModbusPdu", pdu.size());
            const bool coils = r.function == ModbusFunction::kWriteMultipleCoils;
            r.address = load_be16(pdu, 1);
            r.count = load_be16(pdu, 3);
            const std::size_t max = coils ? kMaxWriteBits : kMaxWriteRegisters;
            if (r.count == 0 || r.count > max || r.count > values.size()) {
                return fail(ErrorCode::kWrongLength, "ModbusPdu.quantity", 3);
            }
            const std::size_t bytes = coils ? (r.count + 7U) / 8U : 2U * r.count;
            if (pdu[5] != bytes) return fail(ErrorCode::kInconsistent, "ModbusPdu.byte_count", 5);
            if (pdu.size() != 6 + bytes)
                return fail(ErrorCode::kWrongLength, "ModbusPdu",
                            pdu.size() < 6 + bytes ? pdu.size() : 6 + bytes);
            if (!range_fits(r.address, r.count))
                return fail(ErrorCode::kInconsistent, "ModbusPdu.address", 1);
            if (coils) {
                for (std::size_t i = 0; i < r.count; ++i) values[i] = (pdu[6 + i / 8] >> (i % 8)) & 1U;
                const unsigned used = r.count % 8U;
                if (used != 0 && (pdu[6 + bytes - 1] >> used) != 0) {
                    return fail(ErrorCode::kBadMagic, "ModbusPdu.padding", 6 + bytes - 1);
                }
            } else {
                for (std::size_t i = 0; i < r.count; ++i) values[i] = load_be16(pdu, 6 + 2 * i);
            }
            return r;
        }
        default: break;
    }
    return fail(ErrorCode::kUnknownOpcode, "ModbusPdu.function", 0);
}

Result<std::size_t> encode_write_pdu(ModbusFunction function, std::uint16_t address,
                                     std::span<const std::uint16_t> values, MutableByteSpan out) noexcept {
    switch (function) {
        case ModbusFunction::kWriteSingleCoil:
        case ModbusFunction::kWriteSingleRegister: {
            if (values.size() != 1) return fail(ErrorCode::kWrongLength, "ModbusPdu.quantity", 3);
            std::uint16_t v = values[0];
            if (function == ModbusFunction::kWriteSingleCoil) {
                if (v > 1) return fail(ErrorCode::kFieldOutOfRange, "ModbusPdu.coil_value", 3);
                v = v ? kCoilOn : kCoilOff;
            }
            if (out.size() < 5) return fail(ErrorCode::kWrongLength, "ModbusPdu.out", 0);
            out[0] = static_cast<std::uint8_t>(function);
            store_be16(out, 1, address);
            store_be16(out, 3, v);
            return std::size_t{5};
        }
        case ModbusFunction::kWriteMultipleCoils:
        case ModbusFunction::kWriteMultipleRegisters: {
            const bool coils = function == ModbusFunction::kWriteMultipleCoils;
            const std::size_t max = coils ? kMaxWriteBits : kMaxWriteRegisters;
            if (values.empty() || values.size() > max)
                return fail(ErrorCode::kWrongLength, "ModbusPdu.quantity", 3);
            if (!range_fits(address, values.size()))
                return fail(ErrorCode::kInconsistent, "ModbusPdu.address", 1);
            const std::size_t bytes = coils ? (values.size() + 7U) / 8U : 2U * values.size();
            if (out.size() < 6 + bytes) return fail(ErrorCode::kWrongLength, "ModbusPdu.out", 0);
            out[0] = static_cast<std::uint8_t>(function);
            store_be16(out, 1, address);
            store_be16(out, 3, static_cast<std::uint16_t>(values.size()));
            out[5] = static_cast<std::uint8_t>(bytes);
            if (coils) {
                for (std::size_t i = 0; i < bytes; ++i) out[6 + i] = 0;
                for (std::size_t i = 0; i < values.size(); ++i) {
                    if (values[i] > 1)
                        return fail(ErrorCode::kFieldOutOfRange, "ModbusPdu.coil_value", 6 + i / 8);
                    out[6 + i / 8] = static_cast<std::uint8_t>(out[6 + i / 8] | (values[i] << (i % 8)));
                }
            } else {
                for (std::size_t i = 0; i < values.size(); ++i) store_be16(out, 6 + 2 * i, values[i]);
            }
            return 6 + bytes;
        }
        default: break;
    }
    return fail(ErrorCode::kUnknownOpcode, "ModbusPdu.function", 0);
}

}  // namespace emask::protocol::modbus
