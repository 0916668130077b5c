#include "reference_store.h"

#include <chrono>
#include <cmath>
#include <iostream>
#include <span>
#include <sstream>
#include <vector>

#include <glm/gtc/packing.hpp>

#include <OpenImageIO/imageio.h>

#include "pelt/bake/cache.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/core/files.h"
#include "pelt/engine/reference_gpu.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"

namespace pelt::bench {

namespace fs = std::filesystem;

namespace {

// Bumped whenever the reference renderer changes what it draws, so stale entries are not reused.
constexpr int kReferenceCacheVersion = 3; // 3: the skin channel

void put(std::ostringstream& s, std::span<const float> values) {
    for (const float v : values) {
        s << ' ' << v;
    }
}

} // namespace

std::string reference_key(const engine::ReferenceScene& scene, const engine::ReferenceOptions& options,
                          const bake::BakeResult& bake, uint32_t width, uint32_t height) {
    std::ostringstream s;
    s.precision(9);
    s << "pelt reference " << kReferenceCacheVersion << ' ' << width << 'x' << height << " surface "
      << int(scene.surface.kind) << ' ' << scene.surface.size << ' ' << scene.surface.radius << ' '
      << scene.surface.major_radius << ' ' << scene.surface.minor_radius << " view";
    put(s, std::span(&scene.view_projection[0][0], 16));
    s << " fur " << scene.fur_length << ' ' << scene.tiling.x << ' ' << scene.tiling.y << " albedo";
    put(s, std::span(&scene.albedo[0], 3));
    s << " background";
    put(s, std::span(&scene.background[0], 4));
    s << " lights";
    for (const engine::DirectionalSource& light : scene.lighting.lights) {
        put(s, std::span(&light.direction[0], 3));
        put(s, std::span(&light.radiance[0], 3));
    }
    if (scene.lighting.environment) {
        const engine::EnvironmentMap& map = *scene.lighting.environment;
        s << " environment " << map.width << 'x' << map.height << ' '
          << sha256_hex(std::as_bytes(std::span(map.pixels))) << " rotation";
        put(s, std::span(&scene.lighting.environment_rotation[0][0], 9));
    }
    s << " options " << options.directions << ' ' << options.step << ' ' << options.light_step << ' '
      << options.max_optical_step << ' ' << options.min_transmittance << ' ' << int(options.density) << ' '
      << options.shells << ' ' << int(options.shell_opacity);
    // The light's parts (the diagnostic's variants), named only when not the default so that the keys of
    // the renders made before they existed stay valid.
    const engine::ReferenceOptions defaults;
    if (options.shell_light_point != defaults.shell_light_point || options.skin_own_light ||
        options.light_medium != defaults.light_medium) {
        s << " light " << int(options.shell_light_point) << ' ' << int(options.skin_own_light) << ' '
          << int(options.light_medium);
    }
    // The fibres' highlight, named only when on (the keys of the renders without it stay valid): its
    // parameters and what it reads of the bake, the hair direction and the tint.
    if (scene.highlight_strength > 0.0f) {
        s << " highlight " << scene.highlight_strength << ' ' << scene.highlight_exponent << " direction "
          << sha256_hex(std::as_bytes(std::span(bake.direction))) << " tint "
          << sha256_hex(std::as_bytes(std::span(bake.tint)));
    }
    // Of the bake, what the reference reads (engine/src/reference.cpp): the volume's size and extent,
    // the medium's extinction, the skin below it and the density. Not the SH, the lobes or the settings that
    // made them, so a change of bands, directions or candidates reuses the render.
    const bake::BakeConfig& c = bake.config;
    s << " volume " << c.volume.size[0] << 'x' << c.volume.size[1] << 'x' << c.volume.size[2] << ' '
      << c.volume.tile << ' ' << c.volume.height << " extinction " << c.transfer.extinction << " below "
      << int(c.transfer.below) << " density " << sha256_hex(std::as_bytes(std::span(bake.density)));
    return sha256_hex(s.str());
}

void write_reference_image(const fs::path& path, const engine::ReferenceImage& image) {
    const size_t n = size_t(image.width) * image.height;
    if (n == 0 || image.rgba.size() != n || image.covered.size() != n || image.skin.size() != n) {
        throw Error("cannot write \"" + path.string() +
                    "\": the reference image's arrays do not match its size");
    }
    std::vector<float> pixels(n * 6);
    for (size_t i = 0; i < n; ++i) {
        for (int c = 0; c < 4; ++c) {
            pixels[6 * i + c] = image.rgba[i][c];
        }
        pixels[6 * i + 4] = image.covered[i] ? 1.0f : 0.0f;
        pixels[6 * i + 5] = image.skin[i] ? 1.0f : 0.0f;
    }
    OIIO::ImageSpec spec(int(image.width), int(image.height), 6, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"R", "G", "B", "A", "covered", "skin"};
    spec.alpha_channel = 3;
    spec.attribute("compression", "zip");
    const auto write = [&](const fs::path& temporary) {
        auto output = OIIO::ImageOutput::create("exr");
        if (!output) {
            throw Error(std::string("no exr writer: ") + OIIO::geterror());
        }
        if (!output->open(temporary.string(), spec) ||
            !output->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) || !output->close()) {
            const std::string why = output->geterror();
            throw Error(why.empty() ? "unknown OpenImageIO error" : why);
        }
    };
    // Kept only once it reads back exactly (docs/reliability.md "Outputs"): OpenImageIO may not report a
    // failed write.
    const auto verify = [&](const fs::path& temporary) {
        auto input = OIIO::ImageInput::open(temporary.string());
        std::vector<float> back(pixels.size());
        if (!input || input->spec().width != spec.width || input->spec().height != spec.height ||
            input->spec().nchannels != spec.nchannels ||
            !input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, back.data()) ||
            back != pixels) {
            throw Error("it does not read back as written");
        }
    };
    write_atomically(path, write, verify);
}

std::optional<engine::ReferenceImage> read_reference_image(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) {
        return std::nullopt;
    }
    const std::string name = "\"" + path.string() + "\": ";
    auto input = OIIO::ImageInput::open(path.string());
    if (!input) {
        throw Error("cannot read " + name + OIIO::geterror());
    }
    const OIIO::ImageSpec& spec = input->spec();
    if (spec.nchannels != 6 || spec.channelnames.size() != 6 || spec.channelnames[4] != "covered" ||
        spec.channelnames[5] != "skin" || spec.width < 1 || spec.height < 1) {
        throw Error(name + "not a reference image (expected channels R, G, B, A, covered, skin)");
    }
    engine::ReferenceImage image;
    image.width = uint32_t(spec.width);
    image.height = uint32_t(spec.height);
    const size_t n = size_t(image.width) * image.height;
    std::vector<float> pixels(n * 6);
    if (!input->read_image(0, 0, 0, 6, OIIO::TypeDesc::FLOAT, pixels.data())) {
        throw Error("cannot read " + name + input->geterror());
    }
    image.rgba.resize(n);
    image.covered.resize(n);
    image.skin.resize(n);
    for (size_t i = 0; i < n; ++i) {
        for (int c = 0; c < 4; ++c) {
            const float v = pixels[6 * i + c];
            if (!std::isfinite(v)) {
                throw Error(name + "pixel " + std::to_string(i % image.width) + ", " +
                            std::to_string(i / image.width) + " is not finite");
            }
            image.rgba[i][c] = v;
        }
        image.covered[i] = pixels[6 * i + 4] > 0.5f ? 1 : 0;
        image.skin[i] = pixels[6 * i + 5] > 0.5f ? 1 : 0;
    }
    return image;
}

double box_psnr(const std::vector<std::byte>& rgba16f, const engine::ReferenceImage& truth, uint32_t block) {
    const uint32_t bw = truth.width / block;
    const uint32_t bh = truth.height / block;
    const std::vector<std::byte> truth16 = engine::to_rgba16f(truth);
    engine::ReferenceImage a;
    engine::ReferenceImage b;
    a.width = b.width = bw;
    a.height = b.height = bh;
    a.rgba.assign(size_t(bw) * bh, glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
    b.rgba = a.rgba;
    a.covered.assign(size_t(bw) * bh, 1);
    b.covered = a.covered;
    const auto* ha = reinterpret_cast<const uint16_t*>(rgba16f.data());
    const auto* hb = reinterpret_cast<const uint16_t*>(truth16.data());
    for (uint32_t y = 0; y < bh * block; ++y) {
        for (uint32_t x = 0; x < bw * block; ++x) {
            const size_t p = size_t(y) * truth.width + x;
            const size_t q = size_t(y / block) * bw + x / block;
            b.covered[q] &= truth.covered[p];
            for (int c = 0; c < 3; ++c) {
                a.rgba[q][c] += glm::unpackHalf1x16(ha[4 * p + c]) / float(block * block);
                b.rgba[q][c] += glm::unpackHalf1x16(hb[4 * p + c]) / float(block * block);
            }
        }
    }
    return engine::compare_with_reference(engine::to_rgba16f(a), b).psnr_srgb8_covered;
}

engine::ReferenceScene default_reference_scene(const std::string& mesh_name, const glm::mat4& view_projection,
                                               const engine::FurLayout& layout, glm::vec4 background) {
    engine::ReferenceScene scene;
    scene.surface = engine::reference_surface(mesh_name);
    scene.view_projection = view_projection;
    scene.fur_length = layout.fur_length;
    scene.tiling = layout.tiling;
    scene.albedo = engine::Frame{}.albedo;
    scene.lighting = engine::default_reference_lighting();
    scene.background = background;
    return scene;
}

engine::ReferenceImage cached_reference(const fs::path& cache_dir, const std::string& name,
                                        const engine::ReferenceScene& scene, const bake::BakeResult& bake,
                                        uint32_t width, uint32_t height, engine::ReferenceOptions options,
                                        double* render_ms, const gpu::Context* gpu) {
    fs::path entry;
    if (!cache_dir.empty()) {
        // The GPU's light integral is the CPU's to float rounding, not bit for bit: kept apart.
        entry = cache_dir / ("reference-" + reference_key(scene, options, bake, width, height) +
                             (gpu != nullptr ? "-gpu" : "") + ".exr");
        if (std::optional<engine::ReferenceImage> image = read_reference_image(entry)) {
            if (image->width != width || image->height != height) {
                throw Error("\"" + entry.string() + "\": " + std::to_string(image->width) + "x" +
                            std::to_string(image->height) + " pixels, expected " + std::to_string(width) +
                            "x" + std::to_string(height));
            }
            std::cerr << name << ": from the cache, " << entry.string() << "\n";
            if (render_ms != nullptr) {
                *render_ms = 0.0;
            }
            return std::move(*image);
        }
    }
    int shown = -1;
    options.progress = [&shown, &name](double fraction) {
        const int percent = int(fraction * 100.0);
        if (percent / 10 != shown / 10) {
            shown = percent;
            std::cerr << name << ": " << percent << "%\n";
        }
    };
    const auto start = std::chrono::steady_clock::now();
    engine::ReferenceImage image =
        gpu != nullptr ? engine::render_reference_gpu(*gpu, scene, bake, width, height, options)
                       : engine::render_reference(scene, bake, width, height, options);
    if (render_ms != nullptr) {
        *render_ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    }
    if (!entry.empty()) {
        fs::create_directories(cache_dir);
        write_reference_image(entry, image);
        std::cerr << name << ": stored " << entry.string() << "\n";
    }
    return image;
}

} // namespace pelt::bench
