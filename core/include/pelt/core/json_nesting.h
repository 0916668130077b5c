#pragma once

// How deep JSON text nests arrays and objects, found without parsing (docs/reliability.md "Limits and
// checks"): the readers of config files, `--set` values, bake files' configs and glTF JSON check it before
// any recursive parser or walk sees the text.

#include <cstddef>
#include <string_view>

namespace pelt {

struct JsonNesting {
    size_t depth = 0;                            // the deepest level reached (up to limit + 1)
    size_t too_deep_at = std::string_view::npos; // the byte where the level passed `limit`, if it did
};

// Scans `text` once (strings skipped, brackets counted) and stops at the first byte where the nesting
// passes `limit`.
JsonNesting scan_json_nesting(std::string_view text, size_t limit);

} // namespace pelt
