// pelt: the command line. `pelt bake` bakes fur (or a user's density volume) into a bake file;
// `pelt info` summarises one; `pelt sh` projects an environment map to SH lighting; `pelt render` draws
// a furry mesh headless into a PNG. docs/bake.md, docs/lighting.md and docs/rendering.md describe every
// option; commands.h lists the files that implement them.
#include <exception>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "commands.h"
#include "pelt/core/temporary_files.h"

int main(int argc, char** argv) {
    // A signal mid-write removes the output's temporary file (docs/reliability.md "Outputs").
    pelt::install_temporary_file_cleanup();
    using pelt::samples::UsageError;
    std::vector<std::string> args(argv + 1, argv + argc);
    const std::map<std::string, std::function<int(const std::vector<std::string>&)>> commands{
        {"bake", &pelt::cli::run_bake},
        {"info", &pelt::cli::run_info},
        {"render", &pelt::cli::run_render},
        {"sh", &pelt::cli::run_sh},
    };
    try {
        if (args.empty()) {
            std::cerr << pelt::cli::usage_text;
            return pelt::samples::exit_usage;
        }
        const std::string command = args[0];
        args.erase(args.begin());
        if (command == "-h" || command == "--help" || command == "help") {
            std::cout << pelt::cli::usage_text;
            return pelt::samples::exit_success;
        }
        const auto found = commands.find(command);
        if (found == commands.end()) {
            throw UsageError("unknown command '" + command + "'");
        }
        return found->second(args);
    } catch (const UsageError& e) {
        std::cerr << "pelt: " << e.what() << "\n(run 'pelt --help' for usage)\n";
        return pelt::samples::exit_usage;
    } catch (const std::exception& e) {
        std::cerr << "pelt: error: " << e.what() << "\n";
        return pelt::samples::exit_error;
    }
}
