// The three light channels of the emask light controller. The names are the
// same everywhere: board configs, CLI, logs, docs.
//   coax   coaxial tracking light
//   photo  diffuse photo light
//   line   line projector
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "emask/protocol/error.hpp"

namespace emask::protocol::modbus {

enum class LightChannel : std::uint8_t {
    kCoax = 0,
    kPhoto = 1,
    kLine = 2,
};

inline constexpr std::size_t kLightChannelCount = 3;
inline constexpr std::array<LightChannel, kLightChannelCount> kAllLightChannels{
    LightChannel::kCoax, LightChannel::kPhoto, LightChannel::kLine};

constexpr std::size_t index_of(LightChannel channel) noexcept { return static_cast<std::size_t>(channel); }

// "coax", "photo", "line" ("unknown" for an out-of-range value).
const char* to_string(LightChannel channel) noexcept;

// Exact, case-sensitive inverse of to_string().
// Errors: kFieldOutOfRange "LightChannel" for any other text.
Result<LightChannel> parse_light_channel(std::string_view name) noexcept;

}  // namespace emask::protocol::modbus
