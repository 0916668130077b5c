// Fuzz target: the bake file reader (docs/bake.md "File format"), from a file as `pelt info` and `pelt render
// --fur` read it (summarize_bake_file, which reads it with read_bake_file) and from memory as the bake cache
// reads a verified entry (read_bake_file over bytes). The input is the file.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_input.h"
#include "pelt/bake/bake_file.h"
#include "pelt/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::filesystem::path path = pelt::fuzz::input_file("bake.exr", data, size);
    try {
        (void)pelt::bake::summarize_bake_file(path);
    } catch (const pelt::Error&) {
    }
    try {
        const pelt::bake::BakeResult bake =
            pelt::bake::read_bake_file(std::as_bytes(std::span(data, size)), "memory.exr");
        const uint64_t voxels = bake.config.voxel_count();
        pelt::fuzz::require(bake.density.size() == voxels &&
                                bake.sh.size() == voxels * bake.config.coeff_count() &&
                                bake.lobes.size() == voxels * bake.config.lobe_floats() &&
                                (bake.tint.empty() || bake.tint.size() == 2 * voxels),
                            "a bake read holds the arrays its config sizes");
    } catch (const pelt::Error&) {
    }
    return 0;
}
