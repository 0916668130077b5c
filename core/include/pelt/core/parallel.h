#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace pelt {

// Runs body(begin, end) over [0, count) in chunks of `grain` on all hardware threads (the CPU twins'
// parallelism). The first exception thrown by a body is rethrown after all threads stop.
template <typename Body>
void parallel_for(size_t count, size_t grain, const Body& body) {
    const size_t threads = std::max<size_t>(1, std::thread::hardware_concurrency());
    grain = std::max<size_t>(1, grain);
    std::atomic<size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    auto worker = [&] {
        for (;;) {
            const size_t begin = next.fetch_add(grain);
            if (begin >= count) {
                return;
            }
            try {
                body(begin, std::min(count, begin + grain));
            } catch (...) {
                std::lock_guard lock(error_mutex);
                if (!error) {
                    error = std::current_exception();
                }
                next = count;
                return;
            }
        }
    };
    std::vector<std::thread> pool;
    for (size_t i = 1; i < threads; ++i) {
        pool.emplace_back(worker);
    }
    worker();
    for (auto& t : pool) {
        t.join();
    }
    if (error) {
        std::rethrow_exception(error);
    }
}

} // namespace pelt
