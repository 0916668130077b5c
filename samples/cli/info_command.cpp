// `pelt info`: a bake file's size, bands, config and value ranges.
#include <iostream>
#include <string>
#include <vector>

#include "commands.h"
#include "pelt/bake/bake_file.h"

namespace pelt::cli {

int run_info(const std::vector<std::string>& args) {
    std::vector<std::string> files;
    samples::CommandLine line("info", usage_text);
    line.positionals(files);
    if (!line.parse(args)) {
        return samples::exit_success;
    }
    if (files.size() != 1) {
        throw samples::UsageError("info: expects exactly one FILE.exr");
    }
    std::cout << bake::summarize_bake_file(files[0]);
    return samples::exit_success;
}

} // namespace pelt::cli
