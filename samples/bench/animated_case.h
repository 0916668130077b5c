#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pelt::bench {

struct AnimatedCaseOptions {
    std::vector<std::string> models; // .gltf/.glb files with animations (--model)
    uint32_t width = 1024;
    uint32_t height = 768;
    uint32_t shells = 16;
    uint32_t rounds = 7;
};

// Runs the animated case (docs/characters.md "Measured"): per model, its first animation played over
// `rounds` frames spread across its cycle; the skinning pass's GPU time against the skin and shell passes
// and against the same frame of the rest pose without skinning. Returns its markdown table.
std::string run_animated_case(const AnimatedCaseOptions& options);

} // namespace pelt::bench
