#pragma once

// The command line of the sample programs (pelt's commands, pelt-viewer, pelt-bench): CLI11 with one set
// of rules for all of them.
// - `--name VALUE`, `--name=VALUE` and `-o VALUE`; a repeated option keeps its last value, a list option
//   (list()) every one.
// - A value may not start with "--": `--mesh --fur x.exr` is refused ("--mesh needs a value, got the option
//   '--fur'") instead of reading "--fur" as a mesh file name (write ./--fur for a file of that name). A
//   value starting with a single '-' is a value, so negative numbers work.
// - `-h` / `--help` anywhere (not as an option's value) prints the program's usage text and nothing else.
// - Each value is converted and checked as it is parsed, before any device work; a bad one is a UsageError
//   naming the option (by its first name: -o for -o/--output) and what it expects ("--size expects WxH,
//   got 'big'"); the programs exit with exit_usage for it.
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pelt/core/enum_names.h"
#include "pelt/core/error.h"

// CLI11 stays inside options.cpp: the programs compile without its headers.
namespace CLI {
class App;
}

namespace pelt::samples {

// Exit statuses, the same in every sample program (tests/cli and tests/viewer check them).
inline constexpr int exit_success = 0;
inline constexpr int exit_error = 1;      // a runtime pelt::Error, or any other exception
inline constexpr int exit_usage = 2;      // a bad command line, refused before any device work
inline constexpr int exit_validation = 3; // the Vulkan validation layer reported a message

// A bad command line.
struct UsageError : Error {
    using Error::Error;
};

// Converters from an option's text, throwing UsageError("<what> expects <...>, got '<text>'").

// A decimal integer in [min, max] (digits only).
uint32_t parse_count(const std::string& text, uint32_t min, uint32_t max, const std::string& what);
// Comma-separated finite numbers ("1,2.5,-3") whose count is one of `counts`; `expected` describes them
// (e.g. "X,Y,Z").
std::vector<float> parse_numbers(const std::string& text, std::initializer_list<size_t> counts,
                                 const std::string& what, const std::string& expected);
// A finite number > 0 (above_zero) or >= 0.
float parse_length(const std::string& text, bool above_zero, const std::string& what,
                   const std::string& expected);

// An image or window size "WxH", each side in [1, max_image_side].
inline constexpr uint32_t max_image_side = 16384;
struct Size {
    uint32_t width = 0;
    uint32_t height = 0;
};
Size parse_size(const std::string& text, const std::string& what);

// The value named `text` in `names` (the enum's table, next to its declaration).
template <typename E, size_t N>
E parse_choice(const EnumNames<E, N>& names, const std::string& text, const std::string& what) {
    if (const std::optional<E> value = enum_from_name(names, text)) {
        return *value;
    }
    throw UsageError(what + " expects " + enum_name_list(names) + ", got '" + text + "'");
}

// Throws pelt::Error when `output`'s directory does not exist: a run fails before its work, not after it.
void check_output_directory(const std::string& output);

// The most shells --shells takes (pelt render, pelt-viewer); far past where more shells change the image.
inline constexpr uint32_t max_shells = 1024;

// One program's (or command's) options.
class CommandLine {
public:
    // `context` prefixes every message ("render" gives "render: --size expects ..."; "" none); `usage` is
    // what --help prints.
    CommandLine(std::string context, std::string usage);
    ~CommandLine();
    CommandLine(const CommandLine&) = delete;
    CommandLine& operator=(const CommandLine&) = delete;

    // An option with a value: `convert` gets its text (never starting with "--") and stores the result,
    // throwing UsageError when it is unusable. `names` as CLI11 takes them ("-o,--output"); messages use
    // the first.
    void option(const std::string& names, std::function<void(const std::string&)> convert);
    // The text as is.
    void option(const std::string& names, std::string& out);
    // A repeatable option: `convert` gets each occurrence, in order.
    void list(const std::string& names, std::function<void(const std::string&)> convert);
    void flag(const std::string& names, bool& out);
    void count(const std::string& names, uint32_t& out, uint32_t min, uint32_t max);
    void size(const std::string& names, Size& out);
    template <typename E, size_t N>
    void choice(const std::string& names, E& out, const EnumNames<E, N>& table) {
        const std::string what = display_name(names);
        option(names,
               [&out, &table, what](const std::string& text) { out = parse_choice(table, text, what); });
    }
    // Arguments that are not options go to `out` (in order); without this they are refused.
    void positionals(std::vector<std::string>& out);

    // Parses `args` (without the program's or command's name). False when --help printed the usage.
    bool parse(const std::vector<std::string>& args);

private:
    static std::string display_name(const std::string& names);
    // Refuses what CLI11 would take in its stride: a missing value at the end, an unknown option, an
    // argument where none is expected. True when --help was asked for.
    bool prescan(const std::vector<std::string>& args) const;
    void check_leftovers() const;

    std::string context_;
    std::string usage_;
    std::unique_ptr<CLI::App> app_;
    bool positionals_ = false;
};

} // namespace pelt::samples
