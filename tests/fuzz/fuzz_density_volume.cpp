// Fuzz target: the density volume of `pelt bake --volume FILE` (read_density_volume). The input is the file.
#include <cstddef>
#include <cstdint>

#include "fuzz_input.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::filesystem::path path = pelt::fuzz::input_file("volume.exr", data, size);
    try {
        const pelt::bake::DensityVolume volume = pelt::bake::read_density_volume(path);
        const auto& s = volume.size;
        pelt::fuzz::require(s[0] >= 1 && s[1] >= 1 && s[2] >= 1 && s[0] <= pelt::bake::max_volume_axis &&
                                s[1] <= pelt::bake::max_volume_axis && s[2] <= pelt::bake::max_volume_axis &&
                                volume.density.size() == uint64_t(s[0]) * s[1] * s[2] &&
                                volume.density.size() <= pelt::bake::max_volume_voxels,
                            "a density volume read is within volume.size's limits");
    } catch (const pelt::Error&) {
    }
    return 0;
}
