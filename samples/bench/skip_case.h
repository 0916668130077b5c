#pragma once

#include <cstdint>
#include <string>

namespace pelt::bench {

// Runs the skip case and returns its markdown table (docs/performance.md "Skipping hidden voxels").
std::string run_skip_case(uint32_t rounds);

} // namespace pelt::bench
