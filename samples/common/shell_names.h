#pragma once

// The names of the shell renderer's per-draw enums in `pelt render` (--evaluation, --opacity, its
// --timings JSON) and pelt-bench. They belong next to the enums in pelt/engine/shell_renderer.h, with the
// other engine enums' tables; they wait here while that header is being reworked.
#include "pelt/core/enum_names.h"
#include "pelt/engine/shell_renderer.h"

namespace pelt::samples {

inline constexpr EnumNames<engine::ShellShading, 2> shell_shading_names{
    {{engine::ShellShading::prt, "prt"}, {engine::ShellShading::fill, "fill"}}};
inline constexpr EnumNames<engine::ShellEvaluation, 3> shell_evaluation_names{
    {{engine::ShellEvaluation::full, "full"},
     {engine::ShellEvaluation::band, "band"},
     {engine::ShellEvaluation::table, "table"}}};
inline constexpr EnumNames<engine::ShellOpacity, 2> shell_opacity_names{
    {{engine::ShellOpacity::medium, "medium"}, {engine::ShellOpacity::coverage, "coverage"}}};

} // namespace pelt::samples
