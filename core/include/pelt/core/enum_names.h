#pragma once

// One vocabulary per enum: each enum declares its table of names next to itself, and the config files,
// the bake file's summary, the engine's labels and every program's options read and write through it, so
// a value is spelled the same way everywhere.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "pelt/core/error.h"

namespace pelt {

template <typename E>
struct EnumName {
    E value;
    std::string_view name;
};

template <typename E, size_t N>
using EnumNames = std::array<EnumName<E>, N>;

// The value spelled `name`, or nullopt when the table has no such name (names are case-sensitive).
template <typename E, size_t N>
constexpr std::optional<E> enum_from_name(const EnumNames<E, N>& names, std::string_view name) {
    for (const EnumName<E>& entry : names) {
        if (entry.name == name) {
            return entry.value;
        }
    }
    return std::nullopt;
}

// The name of `value`; an Error when the table lacks it (a table missing a value is a bug, not input).
template <typename E, size_t N>
constexpr std::string_view enum_to_name(const EnumNames<E, N>& names, E value) {
    for (const EnumName<E>& entry : names) {
        if (entry.value == value) {
            return entry.name;
        }
    }
    throw Error("enum_to_name: value " + std::to_string(static_cast<long long>(value)) + " has no name");
}

// The names for an "expected ..." message, each between `quote`s, the last joined by `last` instead of
// ", ": (quote "", last " or ") gives `float32, float16 or 8-bit`; (quote "\"", last ", ") gives
// `"fibonacci", "random"`.
template <typename E, size_t N>
std::string enum_name_list(const EnumNames<E, N>& names, std::string_view quote = "",
                           std::string_view last = " or ") {
    std::string list;
    for (size_t i = 0; i < N; ++i) {
        if (i > 0) {
            list += i + 1 == N ? last : std::string_view(", ");
        }
        list += quote;
        list += names[i].name;
        list += quote;
    }
    return list;
}

} // namespace pelt
