#include "pulled_session.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "emask/protocol/crc32.hpp"

namespace emask::e2e {
namespace {

namespace fs = std::filesystem;
using drivers::Status;
using drivers::StatusCode;

std::vector<std::uint8_t> read_bytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool ends_with(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

bool PulledSession::has(const std::string& name) const {
    return std::find(files.begin(), files.end(), name) != files.end();
}

std::string PulledSession::describe() const {
    std::string out;
    for (const std::string& p : problems) out += p + "\n";
    return out.empty() ? "(no problems)" : out;
}

drivers::Expected<PulledSession> check_pulled_session(const std::string& dir) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return Status(StatusCode::kNotFound, dir + ": no such folder");
    PulledSession s;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
        if (!e.is_regular_file()) continue;
        const std::string name = e.path().filename().string();
        if (ends_with(name, ".partial"))
            s.problems.push_back(name + ": an unfinished transfer was left behind");
        s.files.push_back(name);
    }
    std::sort(s.files.begin(), s.files.end());
    const fs::path meta_path = fs::path(dir) / "metadata.json";
    if (!fs::exists(meta_path, ec)) return s;
    const auto bytes = read_bytes(meta_path);
    s.metadata = nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
    if (s.metadata.is_discarded() || !s.metadata.is_object())
        return Status(StatusCode::kProtocol, meta_path.string() + ": not a JSON object");
    s.has_metadata = true;
    const auto files = s.metadata.find("files");
    if (files == s.metadata.end() || !files->is_object()) {
        s.problems.push_back("metadata.json has no files table");
        return s;
    }
    for (const auto& [name, sum] : files->items()) {
        s.listed.push_back(name);
        const fs::path path = fs::path(dir) / name;
        if (!fs::exists(path, ec)) {
            s.problems.push_back(name + ": listed in metadata.json but not pulled");
            continue;
        }
        const auto data = read_bytes(path);
        const auto want_bytes = sum.value("bytes", std::uint64_t{0});
        const auto want_crc = sum.value("crc32", std::uint64_t{0});
        if (data.size() != want_bytes)
            s.problems.push_back(name + ": " + std::to_string(data.size()) + " bytes, metadata.json says " +
                                 std::to_string(want_bytes));
        else if (protocol::crc32(data) != want_crc)
            s.problems.push_back(name + ": CRC-32 disagrees with metadata.json");
    }
    return s;
}

std::vector<std::string> compare_with_device(host::device::DeviceClient& client, std::uint32_t session_id,
                                             const std::string& dir, const std::vector<std::string>& names) {
    std::vector<std::string> problems;
    for (const std::string& name : names) {
        auto blob = client.fetch_blob(session_id, name, std::chrono::seconds(60));
        if (!blob) {
            problems.push_back(name + ": the device's blob: " + blob.status().message());
            continue;
        }
        const auto local = read_bytes(fs::path(dir) / name);
        if (local != *blob)
            problems.push_back(name + ": pulled " + std::to_string(local.size()) +
                               " bytes differ from the device's " + std::to_string(blob->size()) + " bytes");
    }
    return problems;
}

}  // namespace emask::e2e
