#pragma once

#include <string>

namespace pelt::bench {

// The direct lights' fit against the exact transmittance (docs/accuracy.md "Direct lights"): over the
// default fur's voxel centres on the plane (the flat bake) and the sphere (the bent bake, its exact light
// through the curved medium), the RMS and mean of transmittance - exact over the directions above each
// level's horizon, for the SH transfer evaluated at a point, the renderer's zonal refit at off-cap weights
// 0 .. 1 and the refit of every m block; and at the default sun where the voxels see it. Returns the
// markdown table.
std::string run_direct_fit_case();

} // namespace pelt::bench
