#include "emask/protocol/modbus/requests.hpp"

#include <algorithm>
#include <optional>

#include "field_names.hpp"

namespace emask::protocol::modbus {
namespace {

using detail::value_name;

// ---- plan building ----

struct Item {
    std::uint16_t address;
    std::uint16_t value;
};

// Items of one table, merged into runs of contiguous addresses.
class RunWriter {
public:
    explicit RunWriter(WritePlan& plan) noexcept : plan_(plan) {}

    // `items` need not be sorted. Returns false if the plan overflows.
    bool add_table(ModbusTable table, std::span<Item> items) noexcept {
        std::sort(items.begin(), items.end(),
                  [](const Item& a, const Item& b) { return a.address < b.address; });
        std::size_t i = 0;
        while (i < items.size()) {
            std::size_t j = i + 1;
            while (j < items.size() && j - i < kMaxPlanValues &&
                   items[j].address == static_cast<std::uint32_t>(items[j - 1].address) + 1) {
                ++j;
            }
            if (plan_.count >= plan_.writes.size()) return false;
            ModbusWrite& w = plan_.writes[plan_.count++];
            const bool coils = table == ModbusTable::kCoil;
            const bool single = j - i == 1;
            w.function =
                coils ? (single ? ModbusFunction::kWriteSingleCoil : ModbusFunction::kWriteMultipleCoils)
                      : (single ? ModbusFunction::kWriteSingleRegister
                                : ModbusFunction::kWriteMultipleRegisters);
            w.address = items[i].address;
            w.count = static_cast<std::uint16_t>(j - i);
            for (std::size_t k = i; k < j; ++k) w.values[k - i] = items[k].value;
            i = j;
        }
        return true;
    }

private:
    WritePlan& plan_;
};

DecodeError plan_overflow() noexcept { return fail(ErrorCode::kInconsistent, "WritePlan", 0); }

// ---- block lookup ----

std::optional<std::uint16_t> lookup(std::span<const RegisterBlock> blocks, ModbusTable table,
                                    std::uint32_t address) noexcept {
    for (const RegisterBlock& b : blocks) {
        if (b.table != table || address < b.address) continue;
        const std::uint32_t offset = address - b.address;
        if (offset < b.values.size()) return b.values[offset];
    }
    return std::nullopt;
}

// Reads a field's words from the blocks; false (with the error set) if missing.
class FieldReader {
public:
    explicit FieldReader(std::span<const RegisterBlock> blocks) noexcept : blocks_(blocks) {}

    Result<std::uint16_t> word(const RegisterField& f, std::uint32_t plus = 0) const noexcept {
        auto v = lookup(blocks_, f.table, f.address + plus);
        if (!v) return fail(ErrorCode::kWrongLength, f.name, f.address + plus);
        return *v;
    }

private:
    std::span<const RegisterBlock> blocks_;
};

// ---- field values ----

// Checks and stores the value of one settings field (coil / holding).
// `words` holds field.width values.
std::optional<DecodeError> set_setting(ControllerSettings& s, const RegisterField& f,
                                       const std::uint16_t* words) {
    const char* name = value_name(f);
    ChannelSettings& ch = s.channel(f.channel);
    switch (f.kind) {
        case FieldKind::kEnable:
            if (words[0] > 1) return fail(ErrorCode::kFieldOutOfRange, name, f.address);
            ch.enabled = words[0] == 1;
            return std::nullopt;
        case FieldKind::kIntensity: {
            auto v = check_permille(words[0], name, f.address);
            if (!v) return v.error();
            ch.intensity_permille = *v;
            return std::nullopt;
        }
        case FieldKind::kStrobeMode: {
            auto v = decode_strobe_mode(words[0], name, f.address);
            if (!v) return v.error();
            ch.strobe_mode = *v;
            return std::nullopt;
        }
        case FieldKind::kStrobeWidth: {
            auto v = check_strobe_width_us(join_u32(words[0], words[1]), name, f.address);
            if (!v) return v.error();
            ch.strobe_width_us = *v;
            return std::nullopt;
        }
        case FieldKind::kMaxDuty: {
            auto v = check_permille(words[0], name, f.address);
            if (!v) return v.error();
            ch.max_duty_permille = *v;
            return std::nullopt;
        }
        case FieldKind::kWatchdogTimeout: {
            auto v = check_watchdog_timeout_ms(words[0], name, f.address);
            if (!v) return v.error();
            s.watchdog_timeout_ms = *v;
            return std::nullopt;
        }
        case FieldKind::kWatchdogFeed: s.watchdog_feed = words[0]; return std::nullopt;
        default: break;
    }
    return fail(ErrorCode::kInconsistent, name, f.address);  // not a settings field
}

std::optional<DecodeError> set_status(ControllerStatus& s, const RegisterField& f, std::uint16_t word) {
    const char* name = value_name(f);
    switch (f.kind) {
        case FieldKind::kTemperature: {
            auto v = decode_temperature_0p1c(word, name, f.address);
            if (!v) return v.error();
            s.channel(f.channel).temperature_0p1c = *v;
            return std::nullopt;
        }
        case FieldKind::kChannelFaults:
            s.channel(f.channel).faults = decode_channel_faults(word);
            return std::nullopt;
        case FieldKind::kDeviceId: s.device_id = word; return std::nullopt;
        case FieldKind::kFirmwareVersion: s.firmware = decode_firmware_version(word); return std::nullopt;
        case FieldKind::kDeviceFaults: s.device_faults = decode_device_faults(word); return std::nullopt;
        default: break;
    }
    return fail(ErrorCode::kInconsistent, name, f.address);
}

// The words a settings field holds (width of them), after range checks.
Result<std::array<std::uint16_t, 2>> setting_words(const ControllerSettings& s,
                                                   const RegisterField& f) noexcept {
    const char* name = value_name(f);
    const ChannelSettings& ch = s.channel(f.channel);
    switch (f.kind) {
        case FieldKind::kEnable:
            return std::array<std::uint16_t, 2>{ch.enabled ? std::uint16_t{1} : std::uint16_t{0}, 0};
        case FieldKind::kIntensity: {
            auto v = check_permille(ch.intensity_permille, name, f.address);
            if (!v) return v.error();
            return std::array<std::uint16_t, 2>{*v, 0};
        }
        case FieldKind::kStrobeMode: {
            auto v = decode_strobe_mode(static_cast<std::uint16_t>(ch.strobe_mode), name, f.address);
            if (!v) return v.error();
            return std::array<std::uint16_t, 2>{static_cast<std::uint16_t>(*v), 0};
        }
        case FieldKind::kStrobeWidth: {
            auto v = check_strobe_width_us(ch.strobe_width_us, name, f.address);
            if (!v) return v.error();
            return split_u32(*v);
        }
        case FieldKind::kMaxDuty: {
            auto v = check_permille(ch.max_duty_permille, name, f.address);
            if (!v) return v.error();
            return std::array<std::uint16_t, 2>{*v, 0};
        }
        case FieldKind::kWatchdogTimeout: {
            auto v = check_watchdog_timeout_ms(s.watchdog_timeout_ms, name, f.address);
            if (!v) return v.error();
            return std::array<std::uint16_t, 2>{*v, 0};
        }
        case FieldKind::kWatchdogFeed: return std::array<std::uint16_t, 2>{s.watchdog_feed, 0};
        default: break;
    }
    return fail(ErrorCode::kInconsistent, name, f.address);
}

Result<std::uint16_t> status_word(const ControllerStatus& s, const RegisterField& f) noexcept {
    const char* name = value_name(f);
    switch (f.kind) {
        case FieldKind::kTemperature:
            return encode_temperature_0p1c(s.channel(f.channel).temperature_0p1c, name, f.address);
        case FieldKind::kChannelFaults: return encode_channel_faults(s.channel(f.channel).faults);
        case FieldKind::kDeviceId: return s.device_id;
        case FieldKind::kFirmwareVersion: return encode_firmware_version(s.firmware);
        case FieldKind::kDeviceFaults: return encode_device_faults(s.device_faults);
        default: break;
    }
    return fail(ErrorCode::kInconsistent, name, f.address);
}

bool is_settings_table(ModbusTable t) noexcept {
    return t == ModbusTable::kCoil || t == ModbusTable::kHoldingRegister;
}

// ---- reads ----

Result<ReadPlan> plan_reads(const RegisterMap& map, std::span<const ModbusTable> tables) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    const RegisterFields fields = register_fields(map);
    ReadPlan plan;
    for (ModbusTable table : tables) {
        std::array<std::uint16_t, kRegisterFieldCount * 2> addresses{};
        std::size_t n = 0;
        for (const RegisterField& f : fields) {
            if (f.table != table) continue;
            for (std::uint32_t k = 0; k < f.width; ++k)
                addresses[n++] = static_cast<std::uint16_t>(f.address + k);
        }
        std::sort(addresses.begin(), addresses.begin() + static_cast<std::ptrdiff_t>(n));
        const bool bits = table == ModbusTable::kCoil || table == ModbusTable::kDiscreteInput;
        const std::size_t limit = bits ? kMaxReadBits : kMaxReadRegisters;
        ModbusFunction function = ModbusFunction::kReadHoldingRegisters;
        switch (table) {
            case ModbusTable::kCoil: function = ModbusFunction::kReadCoils; break;
            case ModbusTable::kDiscreteInput: function = ModbusFunction::kReadDiscreteInputs; break;
            case ModbusTable::kInputRegister: function = ModbusFunction::kReadInputRegisters; break;
            case ModbusTable::kHoldingRegister: function = ModbusFunction::kReadHoldingRegisters; break;
        }
        std::size_t i = 0;
        while (i < n) {
            std::size_t j = i + 1;
            while (j < n && j - i < limit && addresses[j] == static_cast<std::uint32_t>(addresses[j - 1]) + 1)
                ++j;
            plan.reads[plan.count++] = ModbusRead{function, addresses[i], static_cast<std::uint16_t>(j - i)};
            i = j;
        }
    }
    return plan;
}

// Which table a write function addresses, and its count limits.
struct WriteKind {
    ModbusTable table;
    std::size_t min_count;
    std::size_t max_count;
};

std::optional<WriteKind> write_kind(ModbusFunction f) noexcept {
    switch (f) {
        case ModbusFunction::kWriteSingleCoil: return WriteKind{ModbusTable::kCoil, 1, 1};
        case ModbusFunction::kWriteMultipleCoils: return WriteKind{ModbusTable::kCoil, 1, kMaxWriteBits};
        case ModbusFunction::kWriteSingleRegister: return WriteKind{ModbusTable::kHoldingRegister, 1, 1};
        case ModbusFunction::kWriteMultipleRegisters:
            return WriteKind{ModbusTable::kHoldingRegister, 1, kMaxWriteRegisters};
        default: return std::nullopt;
    }
}

std::optional<WriteKind> read_kind(ModbusFunction f) noexcept {
    switch (f) {
        case ModbusFunction::kReadCoils: return WriteKind{ModbusTable::kCoil, 1, kMaxReadBits};
        case ModbusFunction::kReadDiscreteInputs:
            return WriteKind{ModbusTable::kDiscreteInput, 1, kMaxReadBits};
        case ModbusFunction::kReadHoldingRegisters:
            return WriteKind{ModbusTable::kHoldingRegister, 1, kMaxReadRegisters};
        case ModbusFunction::kReadInputRegisters:
            return WriteKind{ModbusTable::kInputRegister, 1, kMaxReadRegisters};
        default: return std::nullopt;
    }
}

// Every address of [address, address + count) must belong to a field of
// `table`, and every field touched must be covered whole.
std::optional<DecodeError> check_coverage(const RegisterFields& fields, ModbusTable table,
                                          std::uint32_t address, std::uint32_t count) noexcept {
    const std::uint32_t end = address + count;
    std::uint32_t covered = 0;
    for (const RegisterField& f : fields) {
        if (f.table != table) continue;
        const std::uint32_t f_end = f.address + f.width;
        if (f_end <= address || f.address >= end) continue;
        if (f.address < address || f_end > end) return fail(ErrorCode::kInconsistent, f.name, f.address);
        covered += f.width;
    }
    if (covered == count) return std::nullopt;
    for (std::uint32_t a = address; a < end; ++a) {
        bool found = false;
        for (const RegisterField& f : fields) {
            if (f.table == table && a >= f.address && a < f.address + f.width) {
                found = true;
                break;
            }
        }
        if (!found) return fail(ErrorCode::kInconsistent, "ModbusRequest.address", a);
    }
    return fail(ErrorCode::kInconsistent, "ModbusRequest.address", address);  // unreachable for a valid map
}

}  // namespace

ModbusException exception_for(const DecodeError& error) noexcept {
    switch (error.code) {
        case ErrorCode::kUnknownOpcode: return ModbusException::kIllegalFunction;
        case ErrorCode::kInconsistent: return ModbusException::kIllegalDataAddress;
        default: return ModbusException::kIllegalDataValue;
    }
}

Result<WritePlan> plan_channel_write(const RegisterMap& map, LightChannel channel,
                                     const ChannelSettings& settings) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    ControllerSettings all;
    all.channel(channel) = settings;
    std::array<Item, 5> registers{};
    std::size_t n = 0;
    Item coil{};
    for (const RegisterField& f : register_fields(map)) {
        if (f.channel != channel || !is_settings_table(f.table)) continue;
        if (f.kind == FieldKind::kWatchdogTimeout || f.kind == FieldKind::kWatchdogFeed) continue;
        auto words = setting_words(all, f);
        if (!words) return words.error();
        if (f.table == ModbusTable::kCoil) {
            coil = Item{static_cast<std::uint16_t>(f.address), (*words)[0]};
            continue;
        }
        for (std::uint32_t k = 0; k < f.width; ++k) {
            registers[n++] = Item{static_cast<std::uint16_t>(f.address + k), (*words)[k]};
        }
    }
    WritePlan plan;
    RunWriter writer(plan);
    Item coils[1] = {coil};
    bool ok = true;
    if (!settings.enabled) ok = ok && writer.add_table(ModbusTable::kCoil, coils);
    ok = ok && writer.add_table(ModbusTable::kHoldingRegister, std::span<Item>(registers.data(), n));
    if (settings.enabled) ok = ok && writer.add_table(ModbusTable::kCoil, coils);
    if (!ok) return plan_overflow();
    return plan;
}

Result<WritePlan> plan_watchdog_timeout(const RegisterMap& map, std::uint16_t timeout_ms) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    auto v = check_watchdog_timeout_ms(timeout_ms, "watchdog_timeout_ms", map.watchdog_timeout_ms);
    if (!v) return v.error();
    WritePlan plan;
    Item item[1] = {{static_cast<std::uint16_t>(map.watchdog_timeout_ms), *v}};
    RunWriter(plan).add_table(ModbusTable::kHoldingRegister, item);
    return plan;
}

Result<WritePlan> plan_watchdog_feed(const RegisterMap& map, std::uint16_t counter) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    WritePlan plan;
    Item item[1] = {{static_cast<std::uint16_t>(map.watchdog_feed), counter}};
    RunWriter(plan).add_table(ModbusTable::kHoldingRegister, item);
    return plan;
}

Result<WritePlan> plan_all_off(const RegisterMap& map) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    std::array<Item, kLightChannelCount> coils{};
    for (LightChannel c : kAllLightChannels) {
        coils[index_of(c)] = Item{static_cast<std::uint16_t>(map.channel(c).enable), 0};
    }
    WritePlan plan;
    RunWriter(plan).add_table(ModbusTable::kCoil, coils);
    return plan;
}

Result<ReadPlan> plan_status_read(const RegisterMap& map) noexcept {
    const ModbusTable tables[] = {ModbusTable::kInputRegister};
    return plan_reads(map, tables);
}

Result<ReadPlan> plan_settings_read(const RegisterMap& map) noexcept {
    const ModbusTable tables[] = {ModbusTable::kCoil, ModbusTable::kHoldingRegister};
    return plan_reads(map, tables);
}

Result<ControllerStatus> decode_status(const RegisterMap& map,
                                       std::span<const RegisterBlock> blocks) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    const FieldReader reader(blocks);
    ControllerStatus status;
    for (const RegisterField& f : register_fields(map)) {
        if (f.table != ModbusTable::kInputRegister) continue;
        auto word = reader.word(f);
        if (!word) return word.error();
        if (auto err = set_status(status, f, *word)) return *err;
    }
    return status;
}

Result<ControllerSettings> decode_settings(const RegisterMap& map,
                                           std::span<const RegisterBlock> blocks) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    const FieldReader reader(blocks);
    ControllerSettings settings;
    for (const RegisterField& f : register_fields(map)) {
        if (!is_settings_table(f.table)) continue;
        std::uint16_t words[2] = {0, 0};
        for (std::uint32_t k = 0; k < f.width; ++k) {
            auto word = reader.word(f, k);
            if (!word) return word.error();
            words[k] = *word;
        }
        if (auto err = set_setting(settings, f, words)) return *err;
    }
    return settings;
}

Result<ControllerSettings> apply_write(const RegisterMap& map, const ControllerSettings& current,
                                       ModbusFunction function, std::uint16_t address,
                                       std::span<const std::uint16_t> values) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    const auto kind = write_kind(function);
    if (!kind) return fail(ErrorCode::kUnknownOpcode, "ModbusRequest.function", 0);
    if (values.size() < kind->min_count || values.size() > kind->max_count) {
        return fail(ErrorCode::kWrongLength, "ModbusRequest.count", address);
    }
    const auto count = static_cast<std::uint32_t>(values.size());
    if (address + count - 1U > 0xFFFFU)
        return fail(ErrorCode::kInconsistent, "ModbusRequest.address", address);
    const RegisterFields fields = register_fields(map);
    if (auto err = check_coverage(fields, kind->table, address, count)) return *err;
    ControllerSettings next = current;
    for (const RegisterField& f : fields) {
        if (f.table != kind->table || f.address < address || f.address >= address + count) continue;
        if (auto err = set_setting(next, f, values.data() + (f.address - address))) return *err;
    }
    return next;
}

Result<ModbusTable> check_read(const RegisterMap& map, ModbusFunction function, std::uint16_t address,
                               std::uint16_t count) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    const auto kind = read_kind(function);
    if (!kind) return fail(ErrorCode::kUnknownOpcode, "ModbusRequest.function", 0);
    if (count < kind->min_count || count > kind->max_count) {
        return fail(ErrorCode::kWrongLength, "ModbusRequest.count", address);
    }
    if (address + count - 1U > 0xFFFFU)
        return fail(ErrorCode::kInconsistent, "ModbusRequest.address", address);
    // A read may cover part of a two-register field; only unmapped addresses are refused.
    const RegisterFields fields = register_fields(map);
    for (std::uint32_t a = address; a < static_cast<std::uint32_t>(address) + count; ++a) {
        bool found = false;
        for (const RegisterField& f : fields) {
            if (f.table == kind->table && a >= f.address && a < f.address + f.width) {
                found = true;
                break;
            }
        }
        if (!found) return fail(ErrorCode::kInconsistent, "ModbusRequest.address", a);
    }
    return kind->table;
}

Result<std::array<RegisterValue, kSettingsValueCount>> encode_settings(
    const RegisterMap& map, const ControllerSettings& settings) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    std::array<RegisterValue, kSettingsValueCount> out{};
    std::size_t n = 0;
    for (const RegisterField& f : register_fields(map)) {
        if (!is_settings_table(f.table)) continue;
        auto words = setting_words(settings, f);
        if (!words) return words.error();
        for (std::uint32_t k = 0; k < f.width; ++k) {
            out[n++] = RegisterValue{f.table, static_cast<std::uint16_t>(f.address + k), (*words)[k]};
        }
    }
    return out;
}

Result<std::array<RegisterValue, kStatusValueCount>> encode_status(const RegisterMap& map,
                                                                   const ControllerStatus& status) noexcept {
    auto checked = validate(map);
    if (!checked) return checked.error();
    std::array<RegisterValue, kStatusValueCount> out{};
    std::size_t n = 0;
    for (const RegisterField& f : register_fields(map)) {
        if (f.table != ModbusTable::kInputRegister) continue;
        auto word = status_word(status, f);
        if (!word) return word.error();
        out[n++] = RegisterValue{f.table, static_cast<std::uint16_t>(f.address), *word};
    }
    return out;
}

}  // namespace emask::protocol::modbus
