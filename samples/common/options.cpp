#include "common/options.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <iostream>
#include <optional>
#include <utility>

namespace pelt::samples {
namespace {

// More digits than this could overflow the conversion; every count the programs take is far smaller.
constexpr size_t max_count_digits = 9;

// `text` as comma-separated finite numbers, or nullopt when a part is empty, not a number or not finite.
std::optional<std::vector<float>> split_numbers(const std::string& text) {
    std::vector<float> out;
    size_t start = 0;
    while (start <= text.size()) {
        const size_t end = std::min(text.find(',', start), text.size());
        const std::string part = text.substr(start, end - start);
        size_t used = 0;
        float v = 0.0f;
        try {
            v = std::stof(part, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (part.empty() || used != part.size() || !std::isfinite(v)) {
            return std::nullopt;
        }
        out.push_back(v);
        start = end + 1;
    }
    return out;
}

bool looks_like_long_option(const std::string& text) {
    return text.rfind("--", 0) == 0;
}

// The one rule about values that look like options, for `--name VALUE` and `--name=VALUE` alike.
void refuse_option_like(const std::string& what, const std::string& text) {
    if (looks_like_long_option(text)) {
        throw UsageError(what + " needs a value, got the option '" + text + "'");
    }
}

} // namespace

uint32_t parse_count(const std::string& text, uint32_t min, uint32_t max, const std::string& what) {
    const bool digits = !text.empty() && text.size() <= max_count_digits &&
                        text.find_first_not_of("0123456789") == std::string::npos;
    const unsigned long v = digits ? std::stoul(text) : 0;
    if (!digits || v < min || v > max) {
        throw UsageError(what + " expects an integer in [" + std::to_string(min) + ", " +
                         std::to_string(max) + "], got '" + text + "'");
    }
    return uint32_t(v);
}

std::vector<float> parse_numbers(const std::string& text, std::initializer_list<size_t> counts,
                                 const std::string& what, const std::string& expected) {
    const std::optional<std::vector<float>> v = split_numbers(text);
    if (!v || std::find(counts.begin(), counts.end(), v->size()) == counts.end()) {
        throw UsageError(what + " expects " + expected + ", got '" + text + "'");
    }
    return *v;
}

float parse_length(const std::string& text, bool above_zero, const std::string& what,
                   const std::string& expected) {
    const std::optional<std::vector<float>> v = split_numbers(text);
    if (!v || v->size() != 1 || !(above_zero ? (*v)[0] > 0.0f : (*v)[0] >= 0.0f)) {
        throw UsageError(what + " expects " + expected + ", got '" + text + "'");
    }
    return (*v)[0];
}

Size parse_size(const std::string& text, const std::string& what) {
    const size_t x = text.find('x');
    if (x == std::string::npos) {
        throw UsageError(what + " expects WxH, got '" + text + "'");
    }
    return {parse_count(text.substr(0, x), 1, max_image_side, what + " width"),
            parse_count(text.substr(x + 1), 1, max_image_side, what + " height")};
}

void check_output_directory(const std::string& output) {
    const std::filesystem::path dir = std::filesystem::path(output).parent_path();
    if (!dir.empty() && !std::filesystem::is_directory(dir)) {
        throw Error("cannot write '" + output + "': directory '" + dir.string() + "' does not exist");
    }
}

CommandLine::CommandLine(std::string context, std::string usage)
    : context_(context.empty() ? "" : context + ": "), usage_(std::move(usage)),
      app_(std::make_unique<CLI::App>()) {
    // --help prints Pelt's own usage text (prescan), not CLI11's generated one.
    app_->set_help_flag();
    // Unknown options and stray arguments are left over and refused in Pelt's words (check_leftovers).
    app_->allow_extras();
    // As every program did before CLI11: the last of a repeated option wins.
    app_->option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
}

CommandLine::~CommandLine() = default;

std::string CommandLine::display_name(const std::string& names) {
    return names.substr(0, names.find(','));
}

void CommandLine::option(const std::string& names, std::function<void(const std::string&)> convert) {
    app_->add_option_function<std::string>(
        names, [what = display_name(names), convert = std::move(convert)](const std::string& text) {
            refuse_option_like(what, text);
            convert(text);
        });
}

void CommandLine::option(const std::string& names, std::string& out) {
    option(names, [&out](const std::string& text) { out = text; });
}

void CommandLine::list(const std::string& names, std::function<void(const std::string&)> convert) {
    app_->add_option_function<std::vector<std::string>>(
            names,
            [what = display_name(names),
             convert = std::move(convert)](const std::vector<std::string>& texts) {
                for (const std::string& text : texts) {
                    refuse_option_like(what, text);
                    convert(text);
                }
            })
        // One value per occurrence: `--set a=1 b.json` leaves b.json a positional.
        ->allow_extra_args(false)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void CommandLine::flag(const std::string& names, bool& out) {
    app_->add_flag(names, out)->disable_flag_override();
}

void CommandLine::count(const std::string& names, uint32_t& out, uint32_t min, uint32_t max) {
    option(names, [&out, min, max, what = display_name(names)](const std::string& text) {
        out = parse_count(text, min, max, what);
    });
}

void CommandLine::size(const std::string& names, Size& out) {
    option(names,
           [&out, what = display_name(names)](const std::string& text) { out = parse_size(text, what); });
}

void CommandLine::positionals(std::vector<std::string>& out) {
    app_->add_option("arguments", out)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    positionals_ = true;
}

bool CommandLine::prescan(const std::vector<std::string>& args) const {
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a == "-h" || a == "--help") {
            return true;
        }
        if (a.size() < 2 || a[0] != '-') {
            continue;
        }
        if (const size_t equals = a.find('='); equals != std::string::npos) {
            const std::string name = a.substr(0, equals);
            const CLI::Option* option = app_->get_option_no_throw(name);
            if (option && option->get_expected_min() == 0) {
                throw UsageError(name + " takes no value, got '" + a + "'");
            }
            // CLI11 reads `--name=` as no value at all.
            if (option && equals + 1 == a.size()) {
                throw UsageError(name + " needs a value");
            }
            continue; // the value is checked with the option's own (refuse_option_like)
        }
        const CLI::Option* option = app_->get_option_no_throw(a);
        if (!option || option->get_expected_min() == 0) {
            continue; // a flag, or unknown (check_leftovers)
        }
        if (i + 1 == args.size()) {
            throw UsageError(a + " needs a value");
        }
        refuse_option_like(a, args[++i]);
    }
    return false;
}

void CommandLine::check_leftovers() const {
    const std::vector<std::string> leftovers = app_->remaining();
    if (leftovers.empty()) {
        return;
    }
    const std::string& first = leftovers.front();
    if (first.size() > 1 && first[0] == '-') {
        throw UsageError("unknown option '" + first + "'");
    }
    throw UsageError("unexpected argument '" + first + "'");
}

bool CommandLine::parse(const std::vector<std::string>& args) {
    try {
        if (prescan(args)) {
            std::cout << usage_;
            return false;
        }
        // CLI11 takes the arguments last first.
        std::vector<std::string> reversed(args.rbegin(), args.rend());
        app_->parse(reversed);
        check_leftovers();
    } catch (const UsageError& e) {
        throw UsageError(context_ + e.what());
    } catch (const CLI::ParseError& e) {
        throw UsageError(context_ + e.what());
    }
    return true;
}

} // namespace pelt::samples
