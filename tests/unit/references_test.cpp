// The repository stands alone: no source or doc file points outside it, and every repository path a
// comment or doc names (a top-level folder, a directory and an extension, e.g. docs/bake.md) exists.
// Moves and renames break such mentions silently; this names each broken one as file:line.
#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

const fs::path kRoot = PELT_SOURCE_DIR;

// What is scanned: the tracked code, build and doc folders, and README.md.
constexpr std::array kFolders = {"engine",  "bake",  "core", "gpu",    "shaders",
                                 "samples", "tests", "docs", "scripts"};
constexpr std::array kExtensions = {".h",  ".hpp", ".cpp", ".c",     ".comp", ".frag", ".vert", ".glsl",
                                    ".md", ".txt", ".sh",  ".cmake", ".in",   ".json", ".py"};

// Written split so that this file does not match itself.
const std::string kMethodNotes = std::string("METHOD") + ".md";
const std::string kWork = std::string("/wo") + "rk/";
const std::string kShared = std::string("../sha") + "red";
// The one way out the repository may take: the optional asset directory the tests read through
// PELT_SHARED_DIR (tests/CMakeLists.txt) and skip without, which the scripts and docs use the same way.
const std::string kSharedAssets = kShared + "/assets";
const std::string kSharedDirDefinition =
    "get_filename_component(PELT_SHARED_DIR ${PROJECT_SOURCE_DIR}/" + kShared;

bool scanned(const fs::path& path) {
    const std::string ext = path.extension().string();
    return path.filename() == "CMakeLists.txt" ||
           std::find(kExtensions.begin(), kExtensions.end(), ext) != kExtensions.end();
}

std::vector<fs::path> files() {
    std::vector<fs::path> out{kRoot / "README.md"};
    for (const char* folder : kFolders) {
        if (!fs::is_directory(kRoot / folder)) {
            continue;
        }
        for (const fs::directory_entry& e : fs::recursive_directory_iterator(kRoot / folder)) {
            if (e.is_regular_file() && scanned(e.path())) {
                out.push_back(e.path());
            }
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

// A mention outside the repository on this line, or "" when none.
std::string outside(const std::string& line) {
    if (line.find(kMethodNotes) != std::string::npos) {
        return kMethodNotes + " is not in the repository (docs/conventions.md holds the conventions)";
    }
    if (line.find(kWork) != std::string::npos) {
        return "absolute path " + kWork + "...";
    }
    for (size_t at = line.find(kShared); at != std::string::npos; at = line.find(kShared, at + 1)) {
        if (line.compare(at, kSharedAssets.size(), kSharedAssets) != 0 &&
            line.find(kSharedDirDefinition) == std::string::npos) {
            return "path outside the repository (" + kShared + ")";
        }
    }
    return "";
}

// Repository paths: a top-level folder, at least one more component and an extension, not preceded by a
// path character (so pelt/engine/mesh.h, an include path, and https://.../docs/x.html are not taken).
const std::regex kPath(R"((^|[^A-Za-z0-9_./-]))"
                       R"(((engine|bake|core|gpu|shaders|samples|tests|docs|scripts|cmake))"
                       R"(/[A-Za-z0-9_./-]*\.[A-Za-z][A-Za-z0-9]*))");

// From the repository root, or from the mentioning file's folder or one above it: a CMakeLists.txt names
// its sources from its own folder (shaders/CMakeLists.txt), a test includes from tests/.
bool resolves(const fs::path& file, const std::string& path) {
    for (fs::path dir = file.parent_path();; dir = dir.parent_path()) {
        if (fs::exists(dir / path)) {
            return true;
        }
        if (dir.native().size() <= kRoot.native().size()) { // the root checked, never above it
            return false;
        }
    }
}

// A placeholder such as shaders/bake/NAME.comp: a component in capitals (README and LICENSE are files).
bool placeholder(const std::string& path) {
    for (const fs::path& part : fs::path(path)) {
        const std::string stem = part.stem().string();
        const bool capitals = stem.size() >= 2 && std::all_of(stem.begin(), stem.end(), [](char c) {
                                  return (c >= 'A' && c <= 'Z') || c == '_';
                              });
        if (capitals && stem != "README" && stem != "LICENSE") {
            return true;
        }
    }
    return false;
}

std::vector<std::string> problems() {
    std::vector<std::string> out;
    for (const fs::path& file : files()) {
        std::ifstream in(file);
        std::string line;
        const std::string name = fs::relative(file, kRoot).generic_string();
        for (int number = 1; std::getline(in, line); ++number) {
            const std::string where = name + ":" + std::to_string(number) + ": ";
            if (const std::string why = outside(line); !why.empty()) {
                out.push_back(where + why);
            }
            if (line.find('/') == std::string::npos) {
                continue;
            }
            for (std::sregex_iterator m(line.begin(), line.end(), kPath), end; m != end; ++m) {
                const std::string path = (*m)[2].str();
                if (!placeholder(path) && !resolves(file, path)) {
                    out.push_back(where + path + " does not exist");
                }
            }
        }
    }
    return out;
}

TEST(References, StayInsideTheRepositoryAndNameExistingFiles) {
    ASSERT_TRUE(fs::is_regular_file(kRoot / "README.md")) << kRoot;
    ASSERT_GT(files().size(), 100u) << "the scan found too few files under " << kRoot;
    std::string report;
    for (const std::string& p : problems()) {
        report += "  " + p + "\n";
    }
    EXPECT_TRUE(report.empty()) << "broken references:\n" << report;
}

} // namespace
