#include "pelt/core/json_nesting.h"

#include <algorithm>

namespace pelt {

JsonNesting scan_json_nesting(std::string_view text, size_t limit) {
    JsonNesting result;
    size_t depth = 0;
    bool in_string = false;
    for (size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (in_string) {
            i += c == '\\' ? 1 : 0;
            in_string = c != '"';
        } else if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            result.depth = std::max(result.depth, ++depth);
            if (depth > limit) {
                result.too_deep_at = i;
                return result;
            }
        } else if ((c == ']' || c == '}') && depth > 0) {
            --depth;
        }
    }
    return result;
}

} // namespace pelt
