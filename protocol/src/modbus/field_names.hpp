// Internal: string literals naming every register map field, for errors.
#pragma once

#include "emask/protocol/modbus/register_map.hpp"

namespace emask::protocol::modbus::detail {

// Order of the per-channel fields, as in register_fields().
enum ChannelField : unsigned {
    kEnableField,
    kIntensityField,
    kStrobeModeField,
    kStrobeWidthField,
    kMaxDutyField,
    kTemperatureField,
    kFaultsField,
};

// "RegisterMap.photo.strobe_width_us": the address in the map.
const char* map_field_name(LightChannel channel, ChannelField field) noexcept;
// "photo.strobe_width_us": the value at that address.
const char* value_field_name(LightChannel channel, ChannelField field) noexcept;
// Device-level value name of a field kind ("watchdog_timeout_ms", ...).
const char* device_value_name(FieldKind kind) noexcept;
// Either of the above for a field.
const char* value_name(const RegisterField& field) noexcept;

}  // namespace emask::protocol::modbus::detail
