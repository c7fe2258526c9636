// The files table of metadata.json: the daemon's object form, the manifest's
// array form, and what is refused.
#include <gtest/gtest.h>

#include <string>

#include "device/session_files.hpp"

namespace emask::host::device {
namespace {

drivers::Expected<SessionTable> parse(const std::string& text) {
    return parse_session_table(
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

TEST(SessionTable, ReadsTheDaemonsObjectForm) {
    auto t = parse(R"({"files": {"tracks.csv": {"bytes": 10, "crc32": 4294967295},
                                 "metadata.json": {"bytes": 1, "crc32": 2}},
                       "incomplete_reason": "stopped"})");
    ASSERT_TRUE(t) << t.status().message();
    ASSERT_EQ(t->files.size(), 1U);  // metadata.json cannot list itself
    EXPECT_EQ(t->files[0].name, "tracks.csv");
    EXPECT_EQ(t->files[0].size_bytes, 10U);
    EXPECT_EQ(t->files[0].crc32, 0xFFFFFFFFU);
    EXPECT_EQ(t->incomplete_reason, "stopped");
}

TEST(SessionTable, ReadsTheManifestArrayFormSortedByName) {
    auto t = parse(R"({"files": [{"name": "b.csv", "size_bytes": 2, "crc32": 3},
                                 {"name": "a.png", "size_bytes": 5, "crc32": 6}]})");
    ASSERT_TRUE(t) << t.status().message();
    ASSERT_EQ(t->files.size(), 2U);
    EXPECT_EQ(t->files[0].name, "a.png");
    EXPECT_EQ(t->files[1].size_bytes, 2U);
    EXPECT_EQ(t->incomplete_reason, "");
}

TEST(SessionTable, RefusesWhatCannotBeTrusted) {
    const struct {
        const char* text;
        const char* words;
    } cases[] = {
        {"not json", "not valid JSON"},
        {"[1]", "not a JSON object"},
        {R"({"kind": "scan"})", "no files table"},
        {R"({"files": 3})", "neither an object nor an array"},
        {R"({"files": {"../x": {"bytes": 1, "crc32": 1}}})", "not a valid blob name"},
        {R"({"files": {"a.csv": {"crc32": 1}}})", "has no size"},
        {R"({"files": {"a.csv": {"bytes": 4294967296, "crc32": 1}}})", "has no size"},
        {R"({"files": {"a.csv": {"bytes": 1, "crc32": -1}}})", "has no crc32"},
        {R"({"files": [{"size_bytes": 1, "crc32": 1}]})", "has no name"},
        {R"({"files": [{"name": "a", "size_bytes": 1, "crc32": 1}, {"name": "a", "size_bytes": 1, "crc32": 1}]})",
         "twice"},
    };
    for (const auto& c : cases) {
        auto t = parse(c.text);
        ASSERT_FALSE(t) << c.text;
        EXPECT_EQ(t.status().code(), drivers::StatusCode::kProtocol) << c.text;
        EXPECT_NE(t.status().message().find(c.words), std::string::npos)
            << c.text << " -> " << t.status().message();
        EXPECT_EQ(t.status().message().rfind("metadata.json: ", 0), 0U) << t.status().message();
    }
}

}  // namespace
}  // namespace emask::host::device
