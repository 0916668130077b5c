#pragma once

// Malformed inputs made by the tests themselves (docs/reliability.md "Limits and checks"): JSON nested
// deeper than any walk should go, Radiance headers that claim more pixels than the file holds, an RGBE file
// of the largest finite values, a bake file whose pelt:config attribute is hostile, one with a NaN density.

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "pelt/bake/bake_file.h"
#include "support/synthetic_bake.h"

namespace pelt::test {

// `levels` nested arrays around 0: "[[[0]]]" for 3.
inline std::string nested_json(size_t levels) {
    return std::string(levels, '[') + "0" + std::string(levels, ']');
}

inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream stream(path, std::ios::binary);
    stream << bytes;
}

// A Radiance header declaring width x height pixels, followed by only `pixels` flat RGBE pixels
// (r, g, b, exponent).
inline void write_hdr(const std::filesystem::path& path, uint64_t width, uint64_t height,
                      const std::vector<std::array<uint8_t, 4>>& pixels) {
    std::string bytes = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y " + std::to_string(height) + " +X " +
                        std::to_string(width) + "\n";
    for (const auto& pixel : pixels) {
        bytes.append(reinterpret_cast<const char*>(pixel.data()), pixel.size());
    }
    write_bytes(path, bytes);
}

// A complete, valid 4 x 2 RGBE file (flat scanlines: narrower than 8 pixels) whose every pixel has
// exponent 255: mantissa 255 times 2^(255 - 136), about 1.7e38, finite as a float.
inline void write_hdr_exponent_255(const std::filesystem::path& path) {
    write_hdr(path, 4, 2, std::vector<std::array<uint8_t, 4>>(8, {255, 255, 255, 255}));
}

// A one-part EXR with the attributes read_bake_file looks at first: pelt:format_version (this build's) and
// `config` as pelt:config.
inline void write_bake_with_config(const std::filesystem::path& path, const std::string& config) {
    auto output = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(output) << OIIO::geterror();
    OIIO::ImageSpec spec(2, 2, 1, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"density"};
    spec.attribute("pelt:format_version", bake::bake_format_version);
    spec.attribute("pelt:config", config);
    ASSERT_TRUE(output->open(path.string(), spec)) << output->geterror();
    const std::vector<float> pixels(4, 0.0f);
    ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << output->geterror();
    ASSERT_TRUE(output->close()) << output->geterror();
}

// `bad`: a copy of the bake file `good`, every part rewritten as float, with the channel named `channel` of
// pixel `pixel` in part `part` set to `value`. The project's writer verifies what it wrote by reading it
// back, so a garbage value has to be put in afterwards, as a damaged or hand-made file would have it.
inline void edit_bake_file(const std::filesystem::path& good, const std::filesystem::path& bad, int part,
                           const std::string& channel, size_t pixel, float value) {
    auto input = OIIO::ImageInput::open(good.string());
    ASSERT_TRUE(input) << OIIO::geterror();
    std::vector<OIIO::ImageSpec> specs;
    std::vector<std::vector<float>> parts;
    for (int k = 0; input->seek_subimage(k, 0); ++k) {
        OIIO::ImageSpec spec = input->spec();
        std::vector<float> pixels(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
        ASSERT_TRUE(input->read_image(k, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()))
            << input->geterror();
        spec.set_format(OIIO::TypeDesc::FLOAT);
        spec.channelformats.clear();
        specs.push_back(spec);
        parts.push_back(std::move(pixels));
    }
    ASSERT_GT(parts.size(), size_t(part));
    const int column = specs[size_t(part)].channelindex(channel);
    ASSERT_GE(column, 0) << "no channel " << channel;
    parts[size_t(part)][pixel * size_t(specs[size_t(part)].nchannels) + size_t(column)] = value;
    auto output = OIIO::ImageOutput::create(bad.string());
    ASSERT_TRUE(output) << OIIO::geterror();
    ASSERT_TRUE(output->open(bad.string(), int(specs.size()), specs.data())) << output->geterror();
    for (size_t k = 0; k < specs.size(); ++k) {
        if (k > 0) {
            ASSERT_TRUE(output->open(bad.string(), specs[k], OIIO::ImageOutput::AppendSubimage))
                << output->geterror();
        }
        ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, parts[k].data())) << output->geterror();
    }
    ASSERT_TRUE(output->close()) << output->geterror();
}

// A 4 x 4 x 2 bake, density 0.5 everywhere but `density` at voxel (1, 2, 1): written by the project's
// writer, then edited.
inline void write_bake_with_density(const std::filesystem::path& path, float density) {
    const std::filesystem::path good = path.string() + ".good.exr";
    bake::write_bake_file(good, blank_bake({4, 4, 2}, 2, 0.5f));
    edit_bake_file(good, path, 1, "density", 2 * 4 + 1, density);
    std::filesystem::remove(good);
}

} // namespace pelt::test
