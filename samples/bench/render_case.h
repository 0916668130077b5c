#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pelt::bench {

struct RenderCaseOptions {
    uint32_t width = 1024;
    uint32_t height = 768;
    uint32_t shells = 16;
    uint32_t rounds = 7;
    // glTF models (--model) added to the per-scene table, in their rest pose.
    std::vector<std::string> models;
};

// Runs the render case and returns its markdown table (docs/rendering.md "Measured").
std::string run_render_case(const RenderCaseOptions& options);

} // namespace pelt::bench
