#include "toml_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <vector>

#include "emask/firmware/board_config.hpp"

namespace emask::firmware::detail {

using drivers::Status;
using drivers::StatusCode;

Status key_error(std::string_view file, std::string_view key, const std::string& why) {
    return Status(StatusCode::kInvalidArgument, std::string(file) + ": " + std::string(key) + ": " + why);
}

std::string format_number(double value) {
    char buf[64];
    auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
    if (ec != std::errc()) return std::to_string(value);
    return std::string(buf, end);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diagonal = up;
        }
    }
    return row[b.size()];
}

TomlReader::TomlReader(const toml::table& root, std::string file, std::filesystem::path base_dir)
    : root_(root), file_(std::move(file)), base_dir_(std::move(base_dir)) {}

void TomlReader::remember(std::string_view key) {
    known_.emplace(key);
    for (std::size_t dot = key.find('.'); dot != std::string_view::npos; dot = key.find('.', dot + 1))
        known_tables_.emplace(key.substr(0, dot));
}

const toml::node* TomlReader::node(std::string_view key) {
    remember(key);
    return root_.at_path(key).node();
}

void TomlReader::mark_opaque(std::string_view key) {
    remember(key);
    opaque_.emplace(key);
}

void TomlReader::fail(std::string_view key, const std::string& why) { fail(key_error(file_, key, why)); }

void TomlReader::fail(const Status& status) {
    if (first_error_.is_ok() && !status.is_ok()) first_error_ = status;
}

void TomlReader::read_string(std::string_view key, std::string& out, bool required) {
    const toml::node* n = node(key);
    if (n == nullptr) {
        if (required) fail(key, "missing (a string is required)");
        return;
    }
    const auto* s = n->as_string();
    if (s == nullptr) return fail(key, "must be a string");
    auto expanded = expand_env(s->get(), file_ + ": " + std::string(key));
    if (!expanded) return fail(expanded.status());
    out = *expanded;
}

void TomlReader::read_bool(std::string_view key, bool& out) {
    const toml::node* n = node(key);
    if (n == nullptr) return;
    const auto* b = n->as_boolean();
    if (b == nullptr) return fail(key, "must be true or false");
    out = b->get();
}

void TomlReader::read_int(std::string_view key, long long& out, long long lo, long long hi, bool required) {
    const toml::node* n = node(key);
    if (n == nullptr) {
        if (required)
            fail(key,
                 "missing (an integer " + std::to_string(lo) + ".." + std::to_string(hi) + " is required)");
        return;
    }
    const auto* i = n->as_integer();
    if (i == nullptr)
        return fail(key, "must be an integer " + std::to_string(lo) + ".." + std::to_string(hi));
    const long long v = i->get();
    if (v < lo || v > hi)
        return fail(key, std::to_string(v) + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
    out = v;
}

void TomlReader::read_double(std::string_view key, double& out, double lo, double hi, bool required) {
    const std::string range = format_number(lo) + ".." + format_number(hi);
    const toml::node* n = node(key);
    if (n == nullptr) {
        if (required) fail(key, "missing (a number " + range + " is required)");
        return;
    }
    double v = 0;
    if (const auto* i = n->as_integer())
        v = static_cast<double>(i->get());
    else if (const auto* f = n->as_floating_point())
        v = f->get();
    else
        return fail(key, "must be a number " + range);
    if (!std::isfinite(v) || v < lo || v > hi) return fail(key, format_number(v) + " is outside " + range);
    out = v;
}

void TomlReader::find_unknown(const toml::table& table, const std::string& prefix, std::string& best_key,
                              std::uint32_t& best_line) const {
    for (const auto& [k, value] : table) {
        const std::string path = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (opaque_.count(path) != 0) continue;
        const bool is_table_key = known_tables_.count(path) != 0;
        if (is_table_key && value.is_table()) {
            find_unknown(*value.as_table(), path, best_key, best_line);
            continue;
        }
        if (known_.count(path) != 0) continue;  // a value we read (its type was checked there)
        const std::uint32_t line = k.source().begin.line;
        if (best_key.empty() || line < best_line) {
            best_key = is_table_key ? path + "\x01" : path;  // \x01: "must be a table" marker
            best_line = line;
        }
    }
}

std::string TomlReader::suggestion(const std::string& unknown) const {
    // The closest known key by spelling, else one with the same last part in
    // another table (a key put under the wrong heading).
    std::string best;
    std::size_t best_distance = std::numeric_limits<std::size_t>::max();
    for (const auto* keys : {&known_, &known_tables_}) {
        for (const std::string& k : *keys) {
            const std::size_t d = edit_distance(unknown, k);
            if (d < best_distance) {
                best_distance = d;
                best = k;
            }
        }
    }
    const std::string_view last = std::string_view(unknown).substr(unknown.rfind('.') + 1);
    if (best_distance <= std::max<std::size_t>(3, last.size() / 3)) return best;
    for (const std::string& k : known_) {
        const std::size_t dot = k.rfind('.');
        if (std::string_view(k).substr(dot == std::string::npos ? 0 : dot + 1) == last) return k;
    }
    return {};
}

Status TomlReader::finish() const {
    std::string unknown;
    std::uint32_t line = 0;
    find_unknown(root_, "", unknown, line);
    if (!unknown.empty()) {
        if (unknown.back() == '\x01') {
            unknown.pop_back();
            return key_error(file_, unknown, "must be a table");
        }
        const std::string hint = suggestion(unknown);
        return key_error(file_, unknown,
                         hint.empty() ? "unknown key (see docs/firmware-config.md)"
                                      : "unknown key (did you mean " + hint + "?)");
    }
    return first_error_;
}

}  // namespace emask::firmware::detail
