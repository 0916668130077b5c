// Grooming maps (docs/characters.md "Grooming").
#include "pelt/engine/groom.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdint>
#include <string>

#include "pelt/core/error.h"

namespace pelt::engine {

GroomMap load_groom_map(const std::filesystem::path& path) {
    const std::string name = "grooming map '" + path.string() + "'";
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        throw Error(name + ": no such file");
    }
    auto input = OIIO::ImageInput::open(path.string());
    if (!input) {
        const std::string message = OIIO::geterror();
        throw Error(name + ": cannot read it (" + (message.empty() ? std::string("unknown error") : message) +
                    ")");
    }
    const OIIO::ImageSpec& spec = input->spec();
    if (spec.width < 1 || spec.height < 1 || uint32_t(spec.width) > kMaxGroomSide ||
        uint32_t(spec.height) > kMaxGroomSide || spec.nchannels < 1) {
        throw Error(name + ": is " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                    " with " + std::to_string(spec.nchannels) + " channels; expected 1 .. " +
                    std::to_string(kMaxGroomSide) + " texels a side and at least one channel");
    }
    const int channels = spec.nchannels >= 2 ? 2 : 1;
    GroomMap map;
    map.width = uint32_t(spec.width);
    map.height = uint32_t(spec.height);
    std::vector<float> values(size_t(map.width) * map.height * size_t(channels));
    if (!input->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, values.data())) {
        throw Error(name + ": cannot read its pixels (" + input->geterror() + ")");
    }
    map.texels.resize(size_t(map.width) * map.height);
    for (size_t i = 0; i < map.texels.size(); ++i) {
        const float length = values[i * size_t(channels)];
        const float density = values[i * size_t(channels) + size_t(channels - 1)];
        if (!(length >= 0.0f && length <= 1.0f) || !(density >= 0.0f && density <= 1.0f)) {
            throw Error(name + ": texel (" + std::to_string(i % map.width) + ", " +
                        std::to_string(i / map.width) + ") holds length " + std::to_string(length) +
                        " and density " + std::to_string(density) + "; expected both in [0, 1]");
        }
        map.texels[i] = {length, density};
    }
    return map;
}

void apply_groom(Mesh& mesh, const GroomMap& map) {
    if (map.width == 0 || map.height == 0 || map.texels.size() != size_t(map.width) * map.height) {
        throw Error("apply_groom: the grooming map is empty or its texels do not match its size");
    }
    const std::vector<glm::vec2>& uvs = mesh.color_uvs.empty() ? mesh.uvs : mesh.color_uvs;
    const auto texel = [&](int64_t x, int64_t y) {
        // Repeat: the floor-modulo keeps negative coordinates in the map.
        const int64_t w = map.width, h = map.height;
        return map.texels[size_t(((y % h) + h) % h * w + ((x % w) + w) % w)];
    };
    mesh.groom.resize(uvs.size());
    for (size_t i = 0; i < uvs.size(); ++i) {
        // Texel centres at (x + 0.5) / width, as a GPU's bilinear filter places them.
        const double fx = double(uvs[i].x) * map.width - 0.5;
        const double fy = double(uvs[i].y) * map.height - 0.5;
        const double x0 = std::floor(fx), y0 = std::floor(fy);
        const float sx = float(fx - x0), sy = float(fy - y0);
        const int64_t x = int64_t(x0), y = int64_t(y0);
        const glm::vec2 top = texel(x, y) * (1.0f - sx) + texel(x + 1, y) * sx;
        const glm::vec2 bottom = texel(x, y + 1) * (1.0f - sx) + texel(x + 1, y + 1) * sx;
        mesh.groom[i] = top * (1.0f - sy) + bottom * sy;
    }
}

} // namespace pelt::engine
