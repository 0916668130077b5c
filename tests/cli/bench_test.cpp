// End-to-end tests of pelt-bench (samples/bench/): the real binary (PELT_BENCH) as a child process in a
// fresh directory. Its numbers are timings and errors, so the tests check what a table must hold (its rows,
// the default marked, the ratios against the default exactly 1 for the default), not the times.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/cli_fixture.h"

namespace {

using pelt::test::contains;
using pelt::test::Outcome;

class BenchCli : public pelt::test::CliTest {
protected:
    Outcome bench(const std::vector<std::string>& args) {
        const std::string out_path = (root_ / "stdout").string();
        const std::string err_path = (root_ / "stderr").string();
        std::vector<std::string> strings{PELT_BENCH};
        strings.insert(strings.end(), args.begin(), args.end());
        std::vector<std::string> environment;
        for (char** variable = environ; *variable != nullptr; ++variable) {
            environment.push_back(*variable);
        }
        return pelt::test::run_child(std::move(strings), std::move(environment), dir_.string(), out_path,
                                     err_path, std::chrono::seconds(300));
    }

    std::vector<std::string> lines_of(const std::filesystem::path& path) {
        std::ifstream in(path);
        std::vector<std::string> lines;
        for (std::string line; std::getline(in, line);) {
            lines.push_back(line);
        }
        return lines;
    }
};

// The cells of a markdown table row, trimmed.
std::vector<std::string> cells(const std::string& row) {
    std::vector<std::string> out;
    std::stringstream in(row);
    std::string cell;
    std::getline(in, cell, '|'); // before the first bar
    while (std::getline(in, cell, '|')) {
        const size_t a = cell.find_first_not_of(' ');
        const size_t b = cell.find_last_not_of(' ');
        out.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
    }
    return out;
}

TEST_F(BenchCli, UnknownCaseIsAUsageErrorNamingIt) {
    const Outcome run = bench({"--case", "no-such-case"});
    EXPECT_EQ(run.status, 2) << run.err;
    EXPECT_TRUE(contains(run.err, "--case")) << run.err;
    EXPECT_TRUE(contains(run.err, "'no-such-case'")) << run.err;
    EXPECT_TRUE(contains(run.err, "render-tessellation")) << run.err; // the cases it expects
}

// render-tessellation (docs/performance.md "Tessellation of the built-in meshes"): one row per
// tessellation, the finest first, the default marked and at exactly 1.00x of itself, its chord error
// growing as the tessellation coarsens; the CSV holds every row but the finest (the truth).
TEST_F(BenchCli, TessellationSweepHasEveryTessellation) {
    const Outcome run = bench({"--case", "render-tessellation", "--rounds", "1", "--reference-size", "64x48",
                               "--markdown", "t.md", "--csv-dir", "csv"});
    ASSERT_EQ(run.status, 0) << run.err;
    std::vector<std::vector<std::string>> rows;
    for (const std::string& line : lines_of(dir_ / "t.md")) {
        if (line.rfind("| ", 0) == 0 && !contains(line, "tessellation |")) {
            rows.push_back(cells(line));
        }
    }
    ASSERT_EQ(rows.size(), 8u);
    EXPECT_EQ(rows[0][0], "192x96");
    EXPECT_EQ(rows[1][0], "96x48 (default)");
    EXPECT_EQ(rows[1][8], "1.00x"); // PRT shells / default PRT
    EXPECT_EQ(rows[1][1], "9216");  // triangles a shell: 2 x 96 x 48
    // The major circle's chord error ("major, tube"), printed to 0.01 px: never smaller for fewer segments.
    double previous = 0.0;
    for (const auto& row : rows) {
        const double chord = std::stod(row[2]);
        EXPECT_GE(chord, previous) << row[0];
        previous = chord;
    }
    EXPECT_GT(previous, std::stod(rows[0][2]));
    const std::vector<std::string> csv = lines_of(dir_ / "csv" / "render-tessellation.csv");
    ASSERT_EQ(csv.size(), 8u); // a header and 7 rows
    EXPECT_TRUE(contains(csv[1], "96x48")) << csv[1];
}

// --curvature-scales: the meshes case bakes the fur at those multiples of the mesh's default curvature
// besides it, one row each on a curved mesh, named with the curvature baked; a scale of 0 is a usage error.
TEST_F(BenchCli, CurvatureScalesAddOneRowEach) {
    const Outcome bad = bench({"--case", "meshes", "--curvature-scales", "0.5,0"});
    EXPECT_EQ(bad.status, 2) << bad.err;
    EXPECT_TRUE(contains(bad.err, "--curvature-scales")) << bad.err;
    const Outcome run =
        bench({"--case", "meshes", "--mesh", "sphere", "--reference-size", "32x24", "--reference-directions",
               "16", "--reference-sample", "5", "--curvature-scales", "0.5,2"});
    ASSERT_EQ(run.status, 0) << run.err;
    std::stringstream in(run.out);
    double default_curvature = 0.0;
    std::vector<std::string> scaled;
    for (std::string line; std::getline(in, line);) {
        const std::vector<std::string> c =
            line.rfind("| sphere |", 0) == 0 ? cells(line) : std::vector<std::string>{};
        if (c.size() < 2) {
            continue;
        }
        const std::string prefix = "PRT default (transfer.curvature ";
        if (c[1].rfind(prefix, 0) == 0) {
            default_curvature = std::stod(c[1].substr(prefix.size()));
        } else if (contains(c[1], " x default = ")) {
            scaled.push_back(c[1]);
        }
    }
    ASSERT_GT(default_curvature, 0.0) << run.out;
    ASSERT_EQ(scaled.size(), 2u) << run.out;
    const auto baked = [](const std::string& name) { return std::stod(name.substr(name.find(" = ") + 3)); };
    EXPECT_TRUE(contains(scaled[0], "curvature 0.500 x default")) << scaled[0];
    EXPECT_NEAR(baked(scaled[0]), 0.5 * default_curvature, 1e-4) << scaled[0];
    EXPECT_TRUE(contains(scaled[1], "curvature 2.000 x default")) << scaled[1];
    EXPECT_NEAR(baked(scaled[1]), 2.0 * default_curvature, 1e-4) << scaled[1];
}

// --mesh-details: the meshes case draws PRT on the built-in mesh with that many times its subdivisions
// besides the default, one row each, against the same reference (the same covered pixels); a detail that is
// not a whole number 1 .. 64 is a usage error.
TEST_F(BenchCli, MeshDetailsAddOneRowEach) {
    for (const char* bad_detail : {"0", "1.5", "65"}) {
        const Outcome bad = bench({"--case", "meshes", "--mesh-details", bad_detail});
        EXPECT_EQ(bad.status, 2) << bad_detail << ": " << bad.err;
        EXPECT_TRUE(contains(bad.err, "--mesh-details")) << bad.err;
    }
    const Outcome run =
        bench({"--case", "meshes", "--mesh", "torus", "--reference-size", "32x24", "--reference-directions",
               "16", "--reference-sample", "5", "--mesh-details", "2,3"});
    ASSERT_EQ(run.status, 0) << run.err;
    std::stringstream in(run.out);
    std::vector<std::vector<std::string>> rows;
    std::string default_covered;
    for (std::string line; std::getline(in, line);) {
        const std::vector<std::string> c =
            line.rfind("| torus |", 0) == 0 ? cells(line) : std::vector<std::string>{};
        if (c.size() < 4) {
            continue;
        }
        if (c[1].rfind("PRT default (", 0) == 0) {
            default_covered = c[3];
        } else if (contains(c[1], "x finer")) {
            rows.push_back(c);
        }
    }
    ASSERT_EQ(rows.size(), 2u) << run.out;
    EXPECT_TRUE(contains(rows[0][1], "facets 2 x finer")) << rows[0][1];
    EXPECT_TRUE(contains(rows[1][1], "facets 3 x finer")) << rows[1][1];
    for (const auto& row : rows) {
        EXPECT_EQ(row[2], "reference") << row[1];
        EXPECT_EQ(row[3], default_covered) << row[1];
        EXPECT_GT(std::stod(row[4]), 10.0) << row[1];
    }
}

// --reference-sample (docs/accuracy.md "Sampled references"): the meshes case with the reference lit in a
// few random 4 x 4 blocks; every row gains the lit pixels' count (whole blocks, at most the blocks drawn)
// and the covered PSNR's 95% range, around the row's own figure. A count of 0 is a usage error.
TEST_F(BenchCli, SampledReferenceRowsCarryTheirRange) {
    const Outcome bad = bench({"--case", "meshes", "--reference-sample", "0"});
    EXPECT_EQ(bad.status, 2) << bad.err;
    EXPECT_TRUE(contains(bad.err, "--reference-sample")) << bad.err;
    const Outcome run = bench({"--case", "meshes", "--mesh", "plane", "--reference-size", "32x24",
                               "--reference-directions", "16", "--reference-sample", "5"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_TRUE(contains(run.err, "5 of ")) << run.err;
    std::stringstream in(run.out);
    size_t rows = 0;
    bool header = false;
    for (std::string line; std::getline(in, line);) {
        if (contains(line, "| mesh | image |")) {
            header = true;
            EXPECT_TRUE(contains(line, "lit covered px | PSNR sRGB8 covered, 95% range dB |")) << line;
            continue;
        }
        if (line.rfind("| plane |", 0) != 0) {
            continue;
        }
        ++rows;
        const std::vector<std::string> c = cells(line);
        ASSERT_GE(c.size(), 18u) << line;
        const size_t lit = std::stoul(c[c.size() - 2]);
        EXPECT_GT(lit, 0u) << line;
        EXPECT_LE(lit, 5u * 16u) << line;
        EXPECT_LE(lit, std::stoul(c[3])) << line; // of the covered pixels
        const std::string& range = c.back();
        const size_t dots = range.find(" .. ");
        if (dots == std::string::npos || c[4] == "identical") {
            continue; // "-": fewer than two blocks of covered pixels in the image compared against
        }
        const double psnr = std::stod(c[4]);
        EXPECT_LE(std::stod(range.substr(0, dots)), psnr) << line;
        const std::string high = range.substr(dots + 4);
        if (high != "identical") {
            EXPECT_GE(std::stod(high), psnr) << line;
        }
    }
    EXPECT_TRUE(header) << run.out;
    EXPECT_GE(rows, 4u) << run.out;
}

} // namespace
