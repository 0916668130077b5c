// Links pelt::bake from an installed tree and runs the CPU bake of a tiny config.
#include <cstdio>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"

int main() {
    pelt::bake::BakeConfig config = pelt::bake::default_config();
    config.volume.size = {4, 4, 2};
    config.transfer.directions = 16;
    config.zh.candidates = 16;
    pelt::bake::BakeOptions options;
    options.backend = pelt::bake::Backend::cpu;
    const pelt::bake::BakeResult result = pelt::bake::bake(config, options);
    std::printf("consumer: %zu voxels, %zu SH values\n", result.density.size(), result.sh.size());
    return result.sh.size() == 32 * 25 ? 0 : 1;
}
