#pragma once

#include <stdexcept>
#include <string>

namespace pelt {

// Every failure Pelt reports to its caller: bad input (naming the file, key or argument and what was
// expected), a missing Vulkan device, a failed Vulkan call. Library code throws; programs catch it at
// main, print what() and exit non-zero.
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& what) : std::runtime_error(what) {}
};

} // namespace pelt
