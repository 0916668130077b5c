// The main of a fuzz target outside libFuzzer (docs/reliability.md "Fuzzing"): runs LLVMFuzzerTestOneInput
// once over every file of the directories given, so that the test suite replays the generated seeds and the
// crashers kept in tests/fuzz/regressions/<target>/ with any compiler. The first directory (the seeds) must
// hold at least one file; the others may be empty or missing. A crash, an abort or an exception other than
// the ones the target catches fails the run, as it would stop libFuzzer.
//
//   pelt_fuzz_replay_<target> SEEDS_DIR [REGRESSIONS_DIR]...
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

// The regular files under `directory`, sorted, so that every run replays them in one order.
std::vector<std::filesystem::path> files_under(const std::filesystem::path& directory) {
    std::vector<std::filesystem::path> files;
    std::error_code ec;
    if (!std::filesystem::is_directory(directory, ec)) {
        return files;
    }
    for (const auto& entry : std::filesystem::recursive_directory_iterator(directory)) {
        if (entry.is_regular_file()) {
            files.push_back(entry.path());
        }
    }
    std::sort(files.begin(), files.end());
    return files;
}

void replay(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) {
        std::fprintf(stderr, "replay: cannot read %s\n", file.c_str());
        std::exit(1);
    }
    std::fprintf(stderr, "replay: %s (%zu bytes)\n", file.c_str(), bytes.size());
    // A copy of exactly `size` bytes, as libFuzzer passes it: reading past it is caught by ASan.
    const std::vector<uint8_t> input(bytes.begin(), bytes.end());
    (void)LLVMFuzzerTestOneInput(input.empty() ? nullptr : input.data(), input.size());
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s SEEDS_DIR [REGRESSIONS_DIR]...\n", argv[0]);
        return 2;
    }
    for (int i = 1; i < argc; ++i) {
        const std::vector<std::filesystem::path> files = files_under(argv[i]);
        if (i == 1 && files.empty()) {
            std::fprintf(stderr, "replay: no seeds in %s (run pelt_fuzz_seeds first)\n", argv[i]);
            return 1;
        }
        for (const std::filesystem::path& file : files) {
            replay(file);
        }
        std::printf("replay: %zu inputs from %s, no failure\n", files.size(), argv[i]);
    }
    return 0;
}
