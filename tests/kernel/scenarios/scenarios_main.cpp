// The kernel-in-the-loop scenarios' main: GoogleTest, plus one summary line
// per test ("PASS Suite.Name 12.3 s" / "FAIL ... : first failure") appended
// to $EMASK_KERNEL_SUMMARY, which the host's run-kernel-suite prints for
// CTest after the guest powers off.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

class SummaryWriter : public testing::EmptyTestEventListener {
public:
    explicit SummaryWriter(std::string path) : path_(std::move(path)) {}

    void OnTestPartResult(const testing::TestPartResult& r) override {
        if (r.failed() && first_failure_.empty()) {
            first_failure_ = std::string(r.file_name() ? r.file_name() : "?") + ":" +
                             std::to_string(r.line_number()) + ": " + r.summary();
            for (char& c : first_failure_)
                if (c == '\n') c = ' ';
            if (first_failure_.size() > 300) first_failure_.resize(300);
        }
    }
    void OnTestStart(const testing::TestInfo&) override { first_failure_.clear(); }
    void OnTestEnd(const testing::TestInfo& info) override {
        FILE* f = std::fopen(path_.c_str(), "a");
        if (f == nullptr) return;
        const auto* r = info.result();
        const char* verdict = r->Skipped() ? "SKIP" : r->Failed() ? "FAIL" : "PASS";
        std::fprintf(f, "%s %s.%s %.1f s%s%s\n", verdict, info.test_suite_name(), info.name(),
                     static_cast<double>(r->elapsed_time()) / 1000.0, first_failure_.empty() ? "" : ": ",
                     first_failure_.c_str());
        std::fclose(f);
    }

private:
    std::string path_;
    std::string first_failure_;
};

}  // namespace

int main(int argc, char** argv) {
    testing::InitGoogleTest(&argc, argv);
    if (const char* path = std::getenv("EMASK_KERNEL_SUMMARY"); path != nullptr && *path != '\0')
        testing::UnitTest::GetInstance()->listeners().Append(new SummaryWriter(path));
    return RUN_ALL_TESTS();
}
