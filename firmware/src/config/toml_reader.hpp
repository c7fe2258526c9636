// TomlReader: typed, range-checked access to a parsed board file that
// remembers every key it was asked about, so that keys nobody asked about
// can be reported as unknown (typos must not silently fall back to defaults).
//
// Reading never stops at the first problem: the first error is kept and
// later reads still register their keys, so that finish() can report an
// unknown key (usually the cause) before the "missing key" it led to.
#pragma once

#include <toml++/toml.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "emask/drivers/status.hpp"

namespace emask::firmware::detail {

// `FILE: KEY: why` as kInvalidArgument.
drivers::Status key_error(std::string_view file, std::string_view key, const std::string& why);

// Shortest decimal form of a number, for messages ("0.5", "1000", "1e+06").
std::string format_number(double value);

// Edit distance (insert, delete, substitute), for "did you mean".
std::size_t edit_distance(std::string_view a, std::string_view b);

class TomlReader {
public:
    TomlReader(const toml::table& root, std::string file, std::filesystem::path base_dir);

    const std::string& file() const noexcept { return file_; }
    const std::filesystem::path& base_dir() const noexcept { return base_dir_; }
    bool ok() const noexcept { return first_error_.is_ok(); }

    // The node at `key` ("table.name"), registering the key; null when absent.
    const toml::node* node(std::string_view key);
    bool has(std::string_view key) { return node(key) != nullptr; }

    // Each reads `key` into `out` when present (else leaves the default, or
    // records "missing" when required). Errors recorded: wrong type, outside
    // lo..hi (named in the message).
    void read_string(std::string_view key, std::string& out, bool required);  // env-expanded
    void read_bool(std::string_view key, bool& out);
    void read_int(std::string_view key, long long& out, long long lo, long long hi, bool required);
    void read_double(std::string_view key, double& out, double lo, double hi, bool required);
    template <typename T>
    void read_uint(std::string_view key, T& out, long long lo, long long hi, bool required = false) {
        long long v = static_cast<long long>(out);
        read_int(key, v, lo, hi, required);
        out = static_cast<T>(v);
    }
    template <typename T>
    void read_optional_uint(std::string_view key, std::optional<T>& out, long long lo, long long hi) {
        if (!has(key)) return;
        long long v = lo;
        read_int(key, v, lo, hi, false);
        out = static_cast<T>(v);
    }

    // Every key under `key` belongs to someone else (e.g. [sim], read by emask-sim).
    void mark_opaque(std::string_view key);

    // Records an error for `key` (only the first one is kept).
    void fail(std::string_view key, const std::string& why);
    void fail(const drivers::Status& status);

    // The first unknown key (earliest in the file) if any, else the first
    // recorded error, else ok.
    drivers::Status finish() const;

private:
    void remember(std::string_view key);
    void find_unknown(const toml::table& table, const std::string& prefix, std::string& best_key,
                      std::uint32_t& best_line) const;
    std::string suggestion(const std::string& unknown) const;

    const toml::table& root_;
    std::string file_;
    std::filesystem::path base_dir_;
    std::set<std::string, std::less<>> known_;         // every key asked for
    std::set<std::string, std::less<>> known_tables_;  // every table on the way to one
    std::set<std::string, std::less<>> opaque_;
    drivers::Status first_error_;
};

}  // namespace emask::firmware::detail
