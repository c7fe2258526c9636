#include "json_util.hpp"

namespace emask::firmware::daemon::testing {

const nlohmann::json* find_key(const nlohmann::json& j, std::string_view key) {
    if (j.is_object()) {
        if (auto it = j.find(std::string(key)); it != j.end()) return &*it;
        for (const auto& [k, v] : j.items())
            if (const nlohmann::json* found = find_key(v, key)) return found;
    } else if (j.is_array()) {
        for (const auto& v : j)
            if (const nlohmann::json* found = find_key(v, key)) return found;
    }
    return nullptr;
}

drivers::Expected<nlohmann::json> parse_json_bytes(std::span<const std::uint8_t> bytes) {
    const std::string text(bytes.begin(), bytes.end());
    try {
        return nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
        return drivers::Status(drivers::StatusCode::kProtocol, std::string("JSON: ") + e.what());
    }
}

}  // namespace emask::firmware::daemon::testing
