#pragma once

#include <cstdint>
#include <string>

namespace pelt::bench {

struct ReferenceCaseOptions {
    uint32_t width = 512;
    uint32_t height = 384;
    uint32_t directions = 1024; // the reference's environment directions
    std::string images;         // directory for the PRT, reference and error PNGs (empty: none written)
    std::string cache;          // directory of reference renders (reference_store.h; empty: none)
};

// The accuracy case (docs/accuracy.md): the default fur on the plane rendered by the shell renderer (PRT,
// on the Vulkan device) in several variants and by the reference renderer (CPU); returns the markdown
// table of PSNRs (also printed as it goes) and writes the images.
std::string run_reference_case(const ReferenceCaseOptions& options);

} // namespace pelt::bench
