// Links pelt::bake and pelt::engine from an installed tree: runs the CPU bake of a tiny config, builds the
// torus and a directional light.
#include <cstdio>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"

int main() {
    pelt::bake::BakeConfig config = pelt::bake::default_config();
    config.volume.size = {4, 4, 2};
    config.transfer.directions = 16;
    config.zh.candidates = 16;
    pelt::bake::BakeOptions options;
    options.backend = pelt::bake::Backend::cpu;
    const pelt::bake::BakeResult result = pelt::bake::bake(config, options);
    const pelt::engine::Mesh torus = pelt::engine::make_builtin("torus");
    const pelt::engine::ShLighting light =
        pelt::engine::directional_light({0.0f, 0.0f, 1.0f}, {1.0f, 1.0f, 1.0f}, 5);
    std::printf("consumer: %zu voxels, %zu SH values, torus %zu indices, light %zu coefficients\n",
                result.density.size(), result.sh.size(), torus.indices.size(), light.coefficients.size());
    return result.sh.size() == 32 * 25 && !torus.indices.empty() && light.coefficients.size() == 25 ? 0 : 1;
}
