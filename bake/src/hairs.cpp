#include "pelt/bake/hairs.h"

#include <glm/geometric.hpp>

#include "pcg32.h"

namespace pelt::bake {

std::vector<HairSpec> generate_hairs(const BakeConfig& config) {
    Pcg32 rng(config.hair.seed);
    Pcg32 tint_rng(config.hair.seed, hair_tint_stream);
    const BakeConfig::Hair::Tint& tint = config.hair.tint;
    std::vector<HairSpec> hairs;
    const float tile = config.volume.tile;
    for (const CoatConfig& coat : config.hair.coats) {
        for (uint32_t n = 0; n < coat.count; ++n) {
            HairSpec hair{};
            hair.root = glm::vec2(rng.uniform() * tile, rng.uniform() * tile);
            hair.base_radius = rng.uniform(coat.radius[0], coat.radius[1]);
            hair.tip_height = rng.uniform(coat.length[0], coat.length[1]);
            // A uniformly random horizontal direction without angles: rejection from the unit disc.
            glm::vec2 direction(0.0f);
            float len2 = 0.0f;
            do {
                direction = glm::vec2(rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f));
                len2 = glm::dot(direction, direction);
            } while (len2 > 1.0f || len2 < 1.0e-6f);
            hair.curl = direction / std::sqrt(len2) * rng.uniform(coat.curl[0], coat.curl[1]);
            hair.value = tint_rng.uniform(1.0f - tint.value_jitter, 1.0f + tint.value_jitter);
            hair.hue = tint_rng.uniform(-tint.hue_jitter, tint.hue_jitter);
            hairs.push_back(hair);
        }
    }
    return hairs;
}

} // namespace pelt::bake
