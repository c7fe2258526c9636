#include "emask/protocol/modbus/register_map.hpp"

#include "field_names.hpp"

namespace emask::protocol::modbus {
namespace detail {
namespace {

constexpr const char* kMapNames[kLightChannelCount][kChannelFieldCount] = {
    {"RegisterMap.coax.enable", "RegisterMap.coax.intensity_permille", "RegisterMap.coax.strobe_mode",
     "RegisterMap.coax.strobe_width_us", "RegisterMap.coax.max_duty_permille",
     "RegisterMap.coax.temperature_0p1c", "RegisterMap.coax.fault_flags"},
    {"RegisterMap.photo.enable", "RegisterMap.photo.intensity_permille", "RegisterMap.photo.strobe_mode",
     "RegisterMap.photo.strobe_width_us", "RegisterMap.photo.max_duty_permille",
     "RegisterMap.photo.temperature_0p1c", "RegisterMap.photo.fault_flags"},
    {"RegisterMap.line.enable", "RegisterMap.line.intensity_permille", "RegisterMap.line.strobe_mode",
     "RegisterMap.line.strobe_width_us", "RegisterMap.line.max_duty_permille",
     "RegisterMap.line.temperature_0p1c", "RegisterMap.line.fault_flags"},
};

constexpr const char* kValueNames[kLightChannelCount][kChannelFieldCount] = {
    {"coax.enable", "coax.intensity_permille", "coax.strobe_mode", "coax.strobe_width_us",
     "coax.max_duty_permille", "coax.temperature_0p1c", "coax.fault_flags"},
    {"photo.enable", "photo.intensity_permille", "photo.strobe_mode", "photo.strobe_width_us",
     "photo.max_duty_permille", "photo.temperature_0p1c", "photo.fault_flags"},
    {"line.enable", "line.intensity_permille", "line.strobe_mode", "line.strobe_width_us",
     "line.max_duty_permille", "line.temperature_0p1c", "line.fault_flags"},
};

ChannelField channel_field_of(FieldKind kind) noexcept {
    switch (kind) {
        case FieldKind::kEnable: return kEnableField;
        case FieldKind::kIntensity: return kIntensityField;
        case FieldKind::kStrobeMode: return kStrobeModeField;
        case FieldKind::kStrobeWidth: return kStrobeWidthField;
        case FieldKind::kMaxDuty: return kMaxDutyField;
        case FieldKind::kTemperature: return kTemperatureField;
        default: return kFaultsField;
    }
}

bool is_channel_kind(FieldKind kind) noexcept {
    switch (kind) {
        case FieldKind::kEnable:
        case FieldKind::kIntensity:
        case FieldKind::kStrobeMode:
        case FieldKind::kStrobeWidth:
        case FieldKind::kMaxDuty:
        case FieldKind::kTemperature:
        case FieldKind::kChannelFaults: return true;
        default: return false;
    }
}

}  // namespace

const char* map_field_name(LightChannel channel, ChannelField field) noexcept {
    return kMapNames[index_of(channel) % kLightChannelCount][field % kChannelFieldCount];
}

const char* value_field_name(LightChannel channel, ChannelField field) noexcept {
    return kValueNames[index_of(channel) % kLightChannelCount][field % kChannelFieldCount];
}

const char* device_value_name(FieldKind kind) noexcept {
    switch (kind) {
        case FieldKind::kWatchdogTimeout: return "watchdog_timeout_ms";
        case FieldKind::kWatchdogFeed: return "watchdog_feed";
        case FieldKind::kDeviceId: return "device_id";
        case FieldKind::kFirmwareVersion: return "firmware_version";
        case FieldKind::kDeviceFaults: return "device_fault_flags";
        default: return "?";
    }
}

const char* value_name(const RegisterField& field) noexcept {
    if (is_channel_kind(field.kind)) return value_field_name(field.channel, channel_field_of(field.kind));
    return device_value_name(field.kind);
}

}  // namespace detail

const char* to_string(ModbusTable table) noexcept {
    switch (table) {
        case ModbusTable::kCoil: return "coil";
        case ModbusTable::kDiscreteInput: return "discrete-input";
        case ModbusTable::kInputRegister: return "input-register";
        case ModbusTable::kHoldingRegister: return "holding-register";
    }
    return "unknown";
}

RegisterMap default_map() noexcept {
    RegisterMap map;
    map.watchdog_timeout_ms = 0;
    map.watchdog_feed = 1;
    map.device_id = 0;
    map.firmware_version = 1;
    map.device_fault_flags = 2;
    for (LightChannel c : kAllLightChannels) {
        const auto i = static_cast<std::uint32_t>(index_of(c));
        ChannelAddresses& a = map.channel(c);
        a.enable = i;
        a.intensity_permille = 2 + 5 * i;
        a.strobe_mode = 3 + 5 * i;
        a.strobe_width_us = 4 + 5 * i;  // and 5 + 5 * i
        a.max_duty_permille = 6 + 5 * i;
        a.temperature_0p1c = 3 + 2 * i;
        a.fault_flags = 4 + 2 * i;
    }
    return map;
}

RegisterFields register_fields(const RegisterMap& map) noexcept {
    RegisterFields fields{};
    std::size_t n = 0;
    for (LightChannel c : kAllLightChannels) {
        const ChannelAddresses& a = map.channel(c);
        auto add = [&](FieldKind kind, detail::ChannelField f, ModbusTable table, std::uint32_t address,
                       std::uint8_t width) {
            fields[n++] = RegisterField{kind, c, table, address, width, detail::map_field_name(c, f)};
        };
        add(FieldKind::kEnable, detail::kEnableField, ModbusTable::kCoil, a.enable, 1);
        add(FieldKind::kIntensity, detail::kIntensityField, ModbusTable::kHoldingRegister,
            a.intensity_permille, 1);
        add(FieldKind::kStrobeMode, detail::kStrobeModeField, ModbusTable::kHoldingRegister, a.strobe_mode,
            1);
        add(FieldKind::kStrobeWidth, detail::kStrobeWidthField, ModbusTable::kHoldingRegister,
            a.strobe_width_us, 2);
        add(FieldKind::kMaxDuty, detail::kMaxDutyField, ModbusTable::kHoldingRegister, a.max_duty_permille,
            1);
        add(FieldKind::kTemperature, detail::kTemperatureField, ModbusTable::kInputRegister,
            a.temperature_0p1c, 1);
        add(FieldKind::kChannelFaults, detail::kFaultsField, ModbusTable::kInputRegister, a.fault_flags, 1);
    }
    auto add_device = [&](FieldKind kind, ModbusTable table, std::uint32_t address, const char* name) {
        fields[n++] = RegisterField{kind, LightChannel::kCoax, table, address, 1, name};
    };
    add_device(FieldKind::kWatchdogTimeout, ModbusTable::kHoldingRegister, map.watchdog_timeout_ms,
               "RegisterMap.watchdog_timeout_ms");
    add_device(FieldKind::kWatchdogFeed, ModbusTable::kHoldingRegister, map.watchdog_feed,
               "RegisterMap.watchdog_feed");
    add_device(FieldKind::kDeviceId, ModbusTable::kInputRegister, map.device_id, "RegisterMap.device_id");
    add_device(FieldKind::kFirmwareVersion, ModbusTable::kInputRegister, map.firmware_version,
               "RegisterMap.firmware_version");
    add_device(FieldKind::kDeviceFaults, ModbusTable::kInputRegister, map.device_fault_flags,
               "RegisterMap.device_fault_flags");
    return fields;
}

Result<RegisterMap> validate(const RegisterMap& map) noexcept {
    const RegisterFields fields = register_fields(map);
    for (const RegisterField& f : fields) {
        if (f.address > 0xFFFFU || f.address + f.width - 1U > 0xFFFFU) {
            return fail(ErrorCode::kFieldOutOfRange, f.name, f.address);
        }
    }
    for (std::size_t j = 0; j < fields.size(); ++j) {
        for (std::size_t i = 0; i < j; ++i) {
            const RegisterField& a = fields[i];
            const RegisterField& b = fields[j];
            if (a.table != b.table) continue;
            const std::uint32_t lo = a.address > b.address ? a.address : b.address;
            const std::uint32_t a_end = a.address + a.width;  // exclusive; fits, checked above
            const std::uint32_t b_end = b.address + b.width;
            const std::uint32_t hi = a_end < b_end ? a_end : b_end;
            if (lo < hi) return fail(ErrorCode::kInconsistent, b.name, lo);
        }
    }
    return map;
}

}  // namespace emask::protocol::modbus
