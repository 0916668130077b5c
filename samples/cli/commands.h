#pragma once

// pelt's commands, one file each (bake_command.cpp, info_command.cpp, render_command.cpp, sh_command.cpp),
// and what they share (commands.cpp): the usage text, the progress bar, the validation report and the
// Vulkan context of --validate/--device. main.cpp dispatches.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "common/options.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::cli {

// Every command's options; `pelt --help` and `pelt COMMAND --help` print it.
extern const char* const usage_text;

// Each takes the arguments after the command's name and returns the exit status; a bad command line
// throws samples::UsageError, a failure pelt::Error.
int run_bake(const std::vector<std::string>& args);
int run_info(const std::vector<std::string>& args);
int run_render(const std::vector<std::string>& args);
int run_sh(const std::vector<std::string>& args);

// A one-line progress bar on stderr, shown only on a terminal and only once the work has run a second.
class ProgressBar {
public:
    ProgressBar();
    ~ProgressBar();
    ProgressBar(const ProgressBar&) = delete;
    ProgressBar& operator=(const ProgressBar&) = delete;

    void update(const char* stage, double fraction);
    void finish();

private:
    bool enabled_;
    bool shown_ = false;
    std::chrono::steady_clock::time_point start_;
};

// The device of --validate (with synchronization validation) and --device NAME.
std::unique_ptr<gpu::Context> create_context(bool validate, const std::string& device);

// samples::exit_success, or after printing the validation layer's messages, samples::exit_validation.
// No context, or one without validation: exit_success.
int report_validation(const gpu::Context* ctx);

// "cpu (N threads)": the --timings device of work done on the CPU.
std::string cpu_device_name();

} // namespace pelt::cli
