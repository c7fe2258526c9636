#include "device/session_files.hpp"

#include <algorithm>
#include <limits>

#include <nlohmann/json.hpp>

#include "emask/protocol/hid/command.hpp"

namespace emask::host::device {
namespace {

using drivers::Status;
using drivers::StatusCode;
using nlohmann::json;

Status bad(const std::string& what) { return Status(StatusCode::kProtocol, "metadata.json: " + what); }

// A u32 field of a files entry: a JSON unsigned integer that fits.
bool read_u32(const json& entry, const char* key, std::uint64_t& out) {
    const auto it = entry.find(key);
    if (it == entry.end() || !it->is_number_unsigned()) return false;
    const auto value = it->get<std::uint64_t>();
    if (value > std::numeric_limits<std::uint32_t>::max()) return false;
    out = value;
    return true;
}

drivers::Expected<TableEntry> read_entry(const std::string& name, const json& entry) {
    if (!protocol::hid::is_valid_blob_name(name))
        return bad("files entry '" + name +
                   "' is not a valid blob name ([A-Za-z0-9._-], 1..32, no leading '.')");
    if (!entry.is_object()) return bad("files entry '" + name + "' is not an object");
    TableEntry out;
    out.name = name;
    if (!read_u32(entry, "bytes", out.size_bytes) && !read_u32(entry, "size_bytes", out.size_bytes))
        return bad("files entry '" + name + "' has no size (bytes/size_bytes: an integer < 2^32)");
    std::uint64_t crc = 0;
    if (!read_u32(entry, "crc32", crc))
        return bad("files entry '" + name + "' has no crc32 (an integer < 2^32)");
    out.crc32 = static_cast<std::uint32_t>(crc);
    return out;
}

}  // namespace

drivers::Expected<SessionTable> parse_session_table(std::span<const std::uint8_t> metadata_json) {
    const json doc =
        json::parse(metadata_json.begin(), metadata_json.end(), nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded()) return bad("not valid JSON");
    if (!doc.is_object()) return bad("not a JSON object");
    SessionTable table;
    if (const auto reason = doc.find("incomplete_reason"); reason != doc.end() && reason->is_string())
        table.incomplete_reason = reason->get<std::string>();
    const auto files = doc.find("files");
    if (files == doc.end()) return bad("no files table");
    if (files->is_object()) {
        for (const auto& item : files->items()) {
            auto entry = read_entry(item.key(), item.value());
            if (!entry) return entry.status();
            table.files.push_back(std::move(*entry));
        }
    } else if (files->is_array()) {
        for (const json& item : *files) {
            const auto name = item.is_object() ? item.find("name") : item.end();
            if (!item.is_object() || name == item.end() || !name->is_string())
                return bad("a files[] entry has no name");
            auto entry = read_entry(name->get<std::string>(), item);
            if (!entry) return entry.status();
            table.files.push_back(std::move(*entry));
        }
    } else {
        return bad("files is neither an object nor an array");
    }
    // metadata.json cannot hold its own checksum: it is fetched and checked
    // against the transfer's CRC alone.
    std::erase_if(table.files, [](const TableEntry& e) { return e.name == "metadata.json"; });
    std::sort(table.files.begin(), table.files.end(),
              [](const TableEntry& a, const TableEntry& b) { return a.name < b.name; });
    for (std::size_t i = 1; i < table.files.size(); ++i)
        if (table.files[i].name == table.files[i - 1].name)
            return bad("files lists " + table.files[i].name + " twice");
    return table;
}

}  // namespace emask::host::device
