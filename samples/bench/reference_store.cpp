#include "reference_store.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <span>
#include <sstream>
#include <vector>

#include <glm/gtc/packing.hpp>

#include <OpenImageIO/imageio.h>

#include "pelt/bake/cache.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/core/files.h"
#include "pelt/engine/offscreen.h"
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
    // The diagnostic's parallax (a medium opacity's shells read where their path's light comes from): named
    // only where it is on, so that the keys of the renders made before it stay valid.
    if (options.shells > 0 && options.shell_opacity == engine::ReferenceOptions::ShellOpacity::medium &&
        options.shell_parallax) {
        s << " parallax emission-centre";
    }
    // The diagnostic's exact slab paths, named only where they are on (the same reason).
    if (options.shells > 0 && options.shell_opacity == engine::ReferenceOptions::ShellOpacity::medium &&
        options.shell_slab_path) {
        s << " slab-path exact";
    }
    if (options.shells > 0 && options.shell_opacity == engine::ReferenceOptions::ShellOpacity::medium &&
        options.shell_slab_depth) {
        s << " slab-depth exact";
    }
    if (options.shells > 0 && options.shell_opacity == engine::ReferenceOptions::ShellOpacity::medium &&
        options.shell_slab_march) {
        s << " slab-march shells";
    }
    // The light's parts (the diagnostic's variants), named only when not the default so that the keys of
    // the renders made before they existed stay valid.
    const engine::ReferenceOptions defaults;
    if (options.shell_light_point != defaults.shell_light_point || options.skin_own_light ||
        options.light_medium != defaults.light_medium) {
        s << " light " << int(options.shell_light_point) << ' ' << int(options.skin_own_light) << ' '
          << int(options.light_medium);
    }
    // The light without the mesh's own shadow, named only where it is off (the same reason).
    if (!options.mesh_shadows) {
        s << " mesh-shadows off";
    }
    // The fibres' highlight, named only when on (the keys of the renders without it stay valid): its
    // parameters and what it reads of the bake, the hair direction and the tint.
    if (scene.highlight_strength > 0.0f) {
        s << " highlight " << scene.highlight_strength << ' ' << scene.highlight_exponent << " direction "
          << sha256_hex(std::as_bytes(std::span(bake.direction))) << " tint "
          << sha256_hex(std::as_bytes(std::span(bake.tint)));
    } else if (!bake.tint.empty()) {
        // The tint colours the albedo of every sample (named only when the bake has one, so that the keys
        // of the untinted renders stay valid).
        s << " tint " << sha256_hex(std::as_bytes(std::span(bake.tint)));
    }
    // A sampled reference (ReferenceOptions::traced): the pixels it lights.
    if (!options.traced.empty()) {
        s << " traced " << sha256_hex(std::as_bytes(std::span(options.traced)));
    }
    // The baked light media read the bake's SH transfer or its lobes (ReferenceOptions::LightMedium): those
    // and the bands they hold are part of what such a render shows.
    using Medium = engine::ReferenceOptions::LightMedium;
    if (options.light_medium == Medium::baked_sh || options.light_medium == Medium::baked_sh_horizon) {
        s << " sh " << bake.config.transfer.bands << ' ' << sha256_hex(std::as_bytes(std::span(bake.sh)));
    } else if (options.light_medium == Medium::baked_lobes) {
        s << " lobes " << bake.config.transfer.bands << ' '
          << sha256_hex(std::as_bytes(std::span(bake.lobes)));
    } else if (options.light_medium == Medium::baked_lobes_map) {
        s << " lobes " << bake.config.transfer.bands << ' '
          << sha256_hex(std::as_bytes(std::span(bake.lobes))) << " direct-map "
          << bake.config.transfer.direct_map << ' ' << sha256_hex(std::as_bytes(std::span(bake.direct_map)));
    }
    // Of the bake, what every render reads (engine/src/reference.cpp): the volume's size and extent, the
    // medium's extinction, the skin below it and the density. Not the SH, the lobes or the settings that
    // made them unless a baked light medium reads them (above), so a change of bands, directions or
    // candidates reuses the other renders.
    const bake::BakeConfig& c = bake.config;
    s << " volume " << c.volume.size[0] << 'x' << c.volume.size[1] << 'x' << c.volume.size[2] << ' '
      << c.volume.tile << ' ' << c.volume.height << " extinction " << c.transfer.extinction << " below "
      << int(c.transfer.below) << " density " << sha256_hex(std::as_bytes(std::span(bake.density)));
    return sha256_hex(s.str());
}

void write_reference_image(const fs::path& path, const engine::ReferenceImage& image) {
    const size_t n = size_t(image.width) * image.height;
    if (n == 0 || image.rgba.size() != n || image.covered.size() != n || image.skin.size() != n ||
        !(image.traced.empty() || image.traced.size() == n)) {
        throw Error("cannot write \"" + path.string() +
                    "\": the reference image's arrays do not match its size");
    }
    // A sampled reference's mask as a seventh channel.
    const size_t channels = image.traced.empty() ? 6 : 7;
    std::vector<float> pixels(n * channels);
    for (size_t i = 0; i < n; ++i) {
        float* pixel = &pixels[channels * i];
        for (int c = 0; c < 4; ++c) {
            pixel[c] = image.rgba[i][c];
        }
        pixel[4] = image.covered[i] ? 1.0f : 0.0f;
        pixel[5] = image.skin[i] ? 1.0f : 0.0f;
        if (channels == 7) {
            pixel[6] = image.traced[i] ? 1.0f : 0.0f;
        }
    }
    OIIO::ImageSpec spec(int(image.width), int(image.height), int(channels), OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"R", "G", "B", "A", "covered", "skin"};
    if (channels == 7) {
        spec.channelnames.push_back("traced");
    }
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
    const size_t channels = size_t(std::max(spec.nchannels, 0));
    if ((channels != 6 && channels != 7) || spec.channelnames.size() != channels ||
        spec.channelnames[4] != "covered" || spec.channelnames[5] != "skin" ||
        (channels == 7 && spec.channelnames[6] != "traced") || spec.width < 1 || spec.height < 1) {
        throw Error(name + "not a reference image (expected channels R, G, B, A, covered, skin and, sampled, "
                           "traced)");
    }
    engine::ReferenceImage image;
    image.width = uint32_t(spec.width);
    image.height = uint32_t(spec.height);
    const size_t n = size_t(image.width) * image.height;
    std::vector<float> pixels(n * channels);
    if (!input->read_image(0, 0, 0, int(channels), OIIO::TypeDesc::FLOAT, pixels.data())) {
        throw Error("cannot read " + name + input->geterror());
    }
    image.rgba.resize(n);
    image.covered.resize(n);
    image.skin.resize(n);
    if (channels == 7) {
        image.traced.resize(n);
    }
    for (size_t i = 0; i < n; ++i) {
        const float* pixel = &pixels[channels * i];
        if (channels == 7) {
            image.traced[i] = pixel[6] > 0.5f ? 1 : 0;
        }
        for (int c = 0; c < 4; ++c) {
            const float v = pixel[c];
            if (!std::isfinite(v)) {
                throw Error(name + "pixel " + std::to_string(i % image.width) + ", " +
                            std::to_string(i / image.width) + " is not finite");
            }
            image.rgba[i][c] = v;
        }
        image.covered[i] = pixel[4] > 0.5f ? 1 : 0;
        image.skin[i] = pixel[5] > 0.5f ? 1 : 0;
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
            b.covered[q] &= truth.covered[p] != 0 && engine::reference_pixel_known(truth, p) ? 1 : 0;
            for (int c = 0; c < 3; ++c) {
                a.rgba[q][c] += glm::unpackHalf1x16(ha[4 * p + c]) / float(block * block);
                b.rgba[q][c] += glm::unpackHalf1x16(hb[4 * p + c]) / float(block * block);
            }
        }
    }
    return engine::compare_with_reference(engine::to_rgba16f(a), b).psnr_srgb8_covered;
}

namespace {

// The blocks of an image, `block` pixels on a side, from the top left (those at the right and bottom
// edges partial): their count across and down.
glm::uvec2 block_grid(uint32_t width, uint32_t height, uint32_t block) {
    return {(width + block - 1) / block, (height + block - 1) / block};
}

// SplitMix64 (Steele, Lea and Flood, 2014): the sampler's reproducible stream.
uint64_t split_mix(uint64_t& state) {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

} // namespace

std::vector<uint8_t> sample_blocks(const engine::ReferenceImage& coverage, uint32_t block, uint32_t count,
                                   size_t* population) {
    const uint32_t w = coverage.width;
    const uint32_t h = coverage.height;
    if (block == 0 || coverage.covered.size() != size_t(w) * h) {
        throw Error("sample_blocks: a block size of at least 1 and a coverage mask of the image's size");
    }
    const glm::uvec2 grid = block_grid(w, h, block);
    std::vector<uint32_t> candidates;
    for (uint32_t by = 0; by < grid.y; ++by) {
        for (uint32_t bx = 0; bx < grid.x; ++bx) {
            bool any = false;
            for (uint32_t y = by * block; y < std::min(h, (by + 1) * block) && !any; ++y) {
                for (uint32_t x = bx * block; x < std::min(w, (bx + 1) * block) && !any; ++x) {
                    any = coverage.covered[size_t(y) * w + x] != 0;
                }
            }
            if (any) {
                candidates.push_back(by * grid.x + bx);
            }
        }
    }
    if (population != nullptr) {
        *population = candidates.size();
    }
    // The first `count` of a Fisher-Yates shuffle.
    uint64_t state = 0x70656c74u; // fixed, so that a cached sample is found again
    const size_t n = std::min<size_t>(count, candidates.size());
    for (size_t i = 0; i < n; ++i) {
        const size_t j = i + size_t(split_mix(state) % (candidates.size() - i));
        std::swap(candidates[i], candidates[j]);
    }
    std::vector<uint8_t> mask(size_t(w) * h, 0);
    for (size_t i = 0; i < n; ++i) {
        const uint32_t bx = candidates[i] % grid.x;
        const uint32_t by = candidates[i] / grid.x;
        for (uint32_t y = by * block; y < std::min(h, (by + 1) * block); ++y) {
            for (uint32_t x = bx * block; x < std::min(w, (bx + 1) * block); ++x) {
                mask[size_t(y) * w + x] = 1;
            }
        }
    }
    return mask;
}

std::optional<PsnrRange> sampled_psnr_range(const std::vector<std::byte>& rgba16f,
                                            const engine::ReferenceImage& truth, uint32_t block) {
    const uint32_t w = truth.width;
    const uint32_t h = truth.height;
    if (truth.traced.empty() || block == 0) {
        return std::nullopt;
    }
    const std::vector<std::byte> a8 = engine::encode_srgb8(rgba16f, w, h);
    const std::vector<std::byte> b8 = engine::encode_srgb8(engine::to_rgba16f(truth), w, h);
    const std::vector<uint8_t> band = engine::silhouette_band(truth, engine::silhouette_radius);
    // Per block drawn, of its covered pixels in the silhouette band and out of it (compare_with_reference's
    // strata): the squared errors over RGB (x, z) and their count (y, w). The blocks of truth that hold a
    // covered pixel are the population drawn from; the two sets' sizes are the whole image's.
    std::vector<glm::dvec4> blocks;
    size_t population = 0;
    glm::dvec2 strata(0.0); // covered pixels in the band, out of it
    const glm::uvec2 grid = block_grid(w, h, block);
    for (uint32_t by = 0; by < grid.y; ++by) {
        for (uint32_t bx = 0; bx < grid.x; ++bx) {
            glm::dvec4 sums(0.0);
            bool drawn = false;
            bool covered = false;
            for (uint32_t y = by * block; y < std::min(h, (by + 1) * block); ++y) {
                for (uint32_t x = bx * block; x < std::min(w, (bx + 1) * block); ++x) {
                    const size_t p = size_t(y) * w + x;
                    if (truth.covered[p] == 0) {
                        continue;
                    }
                    const bool banded = !band.empty() && band[p] != 0;
                    strata += banded ? glm::dvec2(1.0, 0.0) : glm::dvec2(0.0, 1.0);
                    covered = true;
                    if (truth.traced[p] == 0) {
                        continue;
                    }
                    drawn = true;
                    for (int c = 0; c < 3; ++c) {
                        const double d = double(int(a8[4 * p + c]) - int(b8[4 * p + c]));
                        sums += banded ? glm::dvec4(d * d, 1.0, 0.0, 0.0) : glm::dvec4(0.0, 0.0, d * d, 1.0);
                    }
                }
            }
            population += covered ? 1 : 0;
            if (drawn) {
                blocks.push_back(sums);
            }
        }
    }
    const size_t m = blocks.size();
    glm::dvec4 total(0.0);
    for (const glm::dvec4& b : blocks) {
        total += b;
    }
    if (m < 2 || !(total.y + total.w > 0.0)) {
        return std::nullopt;
    }
    // The estimator compare_with_reference uses: post-stratified, share * R_band + (1 - share) * R_interior
    // with R a ratio of sums over the blocks drawn, when both sets have lit pixels; one ratio over both
    // otherwise. Its variance by linearisation: each block's residual e = share (y_b - R_b n_b) / mean n_b
    // + (1 - share) (y_i - R_i n_i) / mean n_i, var = (1 - m / M) sum e^2 / (m (m - 1)).
    const bool stratified = total.y > 0.0 && total.w > 0.0;
    const double share = stratified ? strata.x / (strata.x + strata.y) : 0.0;
    const glm::dvec2 ratio = stratified ? glm::dvec2(total.x / total.y, total.z / total.w)
                                        : glm::dvec2((total.x + total.z) / (total.y + total.w));
    const glm::dvec2 mean_n =
        stratified ? glm::dvec2(total.y, total.w) / double(m) : glm::dvec2((total.y + total.w) / double(m));
    double spread = 0.0;
    for (const glm::dvec4& b : blocks) {
        const double e = stratified ? share * (b.x - ratio.x * b.y) / mean_n.x +
                                          (1.0 - share) * (b.z - ratio.y * b.w) / mean_n.y
                                    : (b.x + b.z - ratio.x * (b.y + b.w)) / mean_n.x;
        spread += e * e;
    }
    const double mse = stratified ? share * ratio.x + (1.0 - share) * ratio.y : ratio.x;
    const double kept = population > m ? 1.0 - double(m) / double(population) : 0.0;
    const double error = std::sqrt(kept * spread / (double(m) * double(m - 1)));
    const auto to_db = [](double v) {
        return v > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / v) : std::numeric_limits<double>::infinity();
    };
    return PsnrRange{to_db(mse + 1.96 * error), to_db(std::max(0.0, mse - 1.96 * error))};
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
