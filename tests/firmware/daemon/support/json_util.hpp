// JSON helpers for session metadata (metadata.json), whose exact nesting
// belongs to the daemon: tests look keys up wherever they are.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string_view>

#include "emask/drivers/status.hpp"

namespace emask::firmware::daemon::testing {

// The first value stored under `key` in a depth-first walk (objects and
// arrays), or nullptr.
const nlohmann::json* find_key(const nlohmann::json& j, std::string_view key);

// Errors: kProtocol with the parser's message.
drivers::Expected<nlohmann::json> parse_json_bytes(std::span<const std::uint8_t> bytes);

}  // namespace emask::firmware::daemon::testing
