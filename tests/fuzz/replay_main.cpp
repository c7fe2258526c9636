// Replays a fuzzer's committed corpus through its LLVMFuzzerTestOneInput in
// builds without libFuzzer, so every seed and every past crash reproducer is
// a regression test under the ordinary (and sanitizer) builds.
//
// usage: FUZZER CORPUS_DIR_OR_FILE...
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

int replay_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        std::cerr << "replay: cannot read " << path << "\n";
        return 1;
    }
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::cerr << "usage: " << argv[0] << " CORPUS_DIR_OR_FILE...\n";
        return 2;
    }
    int failures = 0;
    std::size_t count = 0;
    for (int i = 1; i < argc; ++i) {
        const std::filesystem::path arg(argv[i]);
        std::error_code ec;
        if (std::filesystem::is_directory(arg, ec)) {
            for (const auto& entry : std::filesystem::recursive_directory_iterator(arg)) {
                if (!entry.is_regular_file()) continue;
                failures += replay_file(entry.path());
                ++count;
            }
        } else {
            failures += replay_file(arg);
            ++count;
        }
    }
    if (count == 0) {
        std::cerr << "replay: no corpus files found\n";
        return 1;
    }
    std::cout << "replayed " << count << " inputs, " << failures << " unreadable\n";
    return failures == 0 ? 0 : 1;
}
