// The seed CSV parser behind `emask track --init`.
#include <gtest/gtest.h>

#include "io/seed_csv.hpp"

namespace emask::host {
namespace {

TEST(SeedCsv, ParsesSeedsWithSpacesCrlfAndBlankLines) {
    const SeedCsv s = parse_seed_csv("id,x,y\r\n3, 10.5, 20.25\r\n\n7,+1e1,0\r\n", "a.csv");
    ASSERT_TRUE(s.ok()) << s.error;
    ASSERT_EQ(s.seeds.size(), 2u);
    EXPECT_EQ(s.seeds[0].id, 3);
    EXPECT_DOUBLE_EQ(s.seeds[0].x_px, 10.5);
    EXPECT_DOUBLE_EQ(s.seeds[0].y_px, 20.25);
    EXPECT_EQ(s.seeds[1].id, 7);
    EXPECT_DOUBLE_EQ(s.seeds[1].x_px, 10.0);
    EXPECT_EQ(s.lines[1], 4);
}

struct BadCase {
    const char* text;
    const char* message;
};

TEST(SeedCsv, NamesTheFileLineAndProblem) {
    const BadCase cases[] = {
        {"", "a.csv:1: empty file"},
        {"x,y,id\n1,2,3\n", "a.csv:1: expected the header 'id,x,y'"},
        {"id,x,y\n", "a.csv:1: no seeds"},
        {"id,x,y\n1,2\n", "a.csv:2: expected 3 fields (id,x,y), got 2"},
        {"id,x,y\n1,2,3,4\n", "a.csv:2: expected 3 fields"},
        {"id,x,y\nseven,2,3\n", "a.csv:2: id 'seven' is not an integer"},
        {"id,x,y\n70000,2,3\n", "a.csv:2: id '70000'"},
        {"id,x,y\n-1,2,3\n", "a.csv:2: id '-1'"},
        {"id,x,y\n1,abc,3\n", "a.csv:2: x 'abc' is not a finite number"},
        {"id,x,y\n1,2,nan\n", "a.csv:2: y 'nan' is not a finite number"},
        {"id,x,y\n1,2,3\n\n1,4,5\n", "a.csv:4: duplicate seed id 1 (first on line 2)"},
        {"id,x,y\n1,2.5.1,3\n", "a.csv:2: x '2.5.1'"},
    };
    for (const BadCase& c : cases) {
        const SeedCsv s = parse_seed_csv(c.text, "a.csv");
        EXPECT_FALSE(s.ok()) << c.text;
        EXPECT_EQ(s.error.rfind(c.message, 0), 0u) << "got: " << s.error;
        EXPECT_TRUE(s.seeds.empty());
    }
}

TEST(SeedCsv, MissingFileIsNamed) {
    const SeedCsv s = read_seed_csv("/nonexistent/seeds.csv");
    EXPECT_FALSE(s.ok());
    EXPECT_EQ(s.error, "/nonexistent/seeds.csv: cannot open the seed file");
}

}  // namespace
}  // namespace emask::host
