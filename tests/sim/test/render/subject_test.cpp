// The subject files: the committed ICT head loads, and missing or broken
// files are errors that name the file.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "emask/sim/render.hpp"
#include "subject.hpp"

namespace emask::sim::render {
namespace {

std::string temp_dir() {
    std::string pattern = testing::TempDir() + "emask-render-XXXXXX";
    char* made = ::mkdtemp(pattern.data());
    EXPECT_NE(made, nullptr);
    return pattern;
}

std::string read_all(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_all(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary);
    out << bytes;
}

TEST(Subject, CommittedIctHeadLoads) {
    auto s = load_subject(EMASK_SIM_DATA_DIR, "");
    ASSERT_TRUE(s) << s.status().message();
    EXPECT_GT(s->neutral_mm.size(), 10000U);
    EXPECT_LT(s->neutral_mm.size(), 65536U);
    EXPECT_EQ(s->shapes.size(), 16U);
    // 39 landmark, forehead and cheek dots plus 35 for 120 Hz x 64 spots
    // (scripts/make-sim-subject): ids 0..38 keep their vertices.
    EXPECT_EQ(s->dots.size(), 74U);
    EXPECT_EQ(s->texture_width, 256U);
    EXPECT_EQ(s->texture_height, 256U);
    EXPECT_EQ(s->performance.channels.size(), 16U);
    EXPECT_EQ(s->performance.sample_count(), 180U);
    int lids = 0;
    for (const auto& d : s->dots) {
        lids += d.flags != 0 ? 1 : 0;
    }
    EXPECT_EQ(lids, 4);
    // The head is centred on the axis in mm: the nose tip 80..130 mm in front of it.
    float max_z = -1e9F;
    for (const auto& p : s->neutral_mm) {
        max_z = std::max(max_z, p.z);
    }
    EXPECT_GT(max_z, 80.0F);
    EXPECT_LT(max_z, 130.0F);
}

TEST(Subject, MissingSubjectFileIsNamed) {
    const std::string dir = temp_dir();
    auto r = make_renderer({}, {dir, ""});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), drivers::StatusCode::kNotFound);
    EXPECT_NE(r.status().message().find(dir + "/ict_head.emsb"), std::string::npos) << r.status().message();
}

TEST(Subject, MissingPerformanceIsNamed) {
    const std::string dir = temp_dir();
    std::filesystem::copy_file(std::string(EMASK_SIM_DATA_DIR) + "/ict_head.emsb", dir + "/ict_head.emsb");
    auto r = make_renderer({}, {dir, "nope"});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), drivers::StatusCode::kNotFound);
    EXPECT_NE(r.status().message().find(dir + "/nope.csv"), std::string::npos) << r.status().message();
}

TEST(Subject, CorruptSubjectFileIsNamed) {
    const std::string dir = temp_dir();
    std::string bytes = read_all(std::string(EMASK_SIM_DATA_DIR) + "/ict_head.emsb");
    ASSERT_GT(bytes.size(), 1000U);
    bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x40);
    write_all(dir + "/ict_head.emsb", bytes);
    auto r = make_renderer({}, {dir, ""});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), drivers::StatusCode::kProtocol);
    EXPECT_NE(r.status().message().find(dir + "/ict_head.emsb"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find("CRC"), std::string::npos) << r.status().message();
}

TEST(Subject, TruncatedAndBadMagicAreErrors) {
    const std::string good = read_all(std::string(EMASK_SIM_DATA_DIR) + "/ict_head.emsb");
    std::vector<std::uint8_t> truncated(good.begin(), good.begin() + 40);
    auto a = parse_subject(truncated, "x.emsb");
    ASSERT_FALSE(a);
    EXPECT_NE(a.status().message().find("x.emsb"), std::string::npos);
    std::vector<std::uint8_t> magic(good.begin(), good.end());
    magic[0] = 'X';
    auto b = parse_subject(magic, "y.emsb");
    ASSERT_FALSE(b);
    EXPECT_NE(b.status().message().find("magic"), std::string::npos) << b.status().message();
    // A consistent CRC over a lying header: the counts are checked too.
    std::vector<std::uint8_t> lying(good.begin(), good.end());
    lying[8] = 0xFF;  // vertex_count low byte
    lying[9] = 0xFF;
    lying[10] = 0xFF;
    const std::uint32_t crc = crc32(lying.data(), lying.size() - 4);
    std::memcpy(lying.data() + lying.size() - 4, &crc, 4);
    auto c = parse_subject(lying, "z.emsb");
    ASSERT_FALSE(c);
    EXPECT_NE(c.status().message().find("vertex_count"), std::string::npos) << c.status().message();
}

TEST(Subject, BadPerformanceNamesLineAndChannel) {
    Subject s = make_procedural_subject();
    auto st = parse_performance("time_s,EyeBlinkLeft\n0,0.1\n0.0167,zz\n", "p.csv", s);
    EXPECT_EQ(st.code(), drivers::StatusCode::kProtocol);
    EXPECT_NE(st.message().find("p.csv: line 3"), std::string::npos) << st.message();
    st = parse_performance("time_s,NoSuchShape\n0,0\n1,0\n", "q.csv", s);
    EXPECT_NE(st.message().find("NoSuchShape"), std::string::npos) << st.message();
    st = parse_performance("time_s,JawOpen\n0,0.5\n0.5,0.25\n", "ok.csv", s);
    EXPECT_TRUE(st) << st.message();
    EXPECT_EQ(s.performance.sample_count(), 2U);
}

TEST(Subject, ProceduralFallbackIsConsistent) {
    const Subject s = make_procedural_subject();
    ASSERT_FALSE(s.dots.empty());
    for (const auto& t : s.triangles) {
        for (const auto v : t) {
            ASSERT_LT(v, s.neutral_mm.size());
        }
    }
    EXPECT_EQ(s.texture_rgb.size(), std::size_t{s.texture_width} * s.texture_height * 3);
    EXPECT_EQ(s.performance.sample_count(), 240U);
}

}  // namespace
}  // namespace emask::sim::render
