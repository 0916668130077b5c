#pragma once

// 8-bit images read and written through OpenImageIO for the image tests of the command line
// (tests/cli/render_models_test.cpp, tests/cli/golden_test.cpp).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

namespace pelt::test {

struct Image8 {
    int width = 0;
    int height = 0;
    int channels = 0;
    std::vector<uint8_t> pixels; // row-major, top row first, `channels` bytes per pixel

    const uint8_t* at(int x, int y) const { return pixels.data() + (size_t(y) * width + x) * channels; }
};

// Reads any image OpenImageIO reads, converted to 8 bits per channel; a failure is a test failure and an
// empty image.
inline Image8 read_image8(const std::filesystem::path& path) {
    Image8 image;
    auto input = OIIO::ImageInput::open(path.string());
    if (!input) {
        ADD_FAILURE() << "cannot read " << path << ": " << OIIO::geterror();
        return image;
    }
    const OIIO::ImageSpec& spec = input->spec();
    std::vector<uint8_t> pixels(size_t(spec.width) * spec.height * spec.nchannels);
    if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, pixels.data())) {
        ADD_FAILURE() << "cannot read " << path << ": " << input->geterror();
        return image;
    }
    image.width = spec.width;
    image.height = spec.height;
    image.channels = spec.nchannels;
    image.pixels = std::move(pixels);
    return image;
}

inline void write_image8(const std::filesystem::path& path, const Image8& image) {
    auto output = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(output) << "cannot write " << path << ": " << OIIO::geterror();
    const OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::UINT8);
    ASSERT_TRUE(output->open(path.string(), spec)) << output->geterror();
    ASSERT_TRUE(output->write_image(OIIO::TypeDesc::UINT8, image.pixels.data())) << output->geterror();
    ASSERT_TRUE(output->close()) << output->geterror();
}

} // namespace pelt::test
