// Fuzz target: environment maps as `pelt render --env` and `pelt sh` read them (load_environment), projected
// to SH by the CPU twin of the GPU projection (project_environment_cpu, 8 bands, the most). The input is the
// file: a Radiance .hdr when it starts with "#?", else an OpenEXR .exr.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_input.h"
#include "pelt/core/error.h"
#include "pelt/engine/lighting.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const bool radiance = size >= 2 && std::memcmp(data, "#?", 2) == 0;
    const std::filesystem::path path = pelt::fuzz::input_file(radiance ? "map.hdr" : "map.exr", data, size);
    try {
        const pelt::engine::EnvironmentMap map = pelt::engine::load_environment(path);
        pelt::fuzz::require(map.width == 2 * map.height && map.width <= pelt::engine::max_environment_width &&
                                map.pixels.size() == size_t(map.width) * map.height,
                            "an environment map read is 2:1 and within the limit");
        const pelt::engine::ShLighting lighting = pelt::engine::project_environment_cpu(map, 8);
        for (const auto& c : lighting.coefficients) {
            pelt::fuzz::require(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b),
                                "a projection that succeeds is finite");
        }
    } catch (const pelt::Error&) {
    }
    return 0;
}
