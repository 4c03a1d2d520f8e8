#include "nurbs_atlas/run_context.h"

#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace nurbs_atlas {
namespace {
/// Set on the workers of a parallelFor: a parallelFor inside one runs on that worker alone
/// (its caller already keeps every core busy; more threads would only be made and joined).
thread_local bool insideWorker = false;
}  // namespace

void parallelFor(int n, int threads, const RunContext* context, const std::function<void(int)>& body) {
    if (n <= 0) return;
    int workers = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
    workers = insideWorker ? 1 : std::max(1, std::min(workers, n));
    std::atomic<int> next{0};
    // The error of the lowest failing index is rethrown, so which error comes out does
    // not depend on timing: every lower index was taken before it and still finishes.
    std::exception_ptr error;
    int errorIndex = n;
    std::mutex errorMutex;
    auto work = [&]() {
        for (;;) {
            if (context && context->cancelled()) return;
            {
                std::lock_guard<std::mutex> lock(errorMutex);
                if (error) return;
            }
            const int i = next.fetch_add(1);
            if (i >= n) return;
            try {
                body(i);
            } catch (...) {
                std::lock_guard<std::mutex> lock(errorMutex);
                if (i < errorIndex) {
                    errorIndex = i;
                    error = std::current_exception();
                }
                return;
            }
        }
    };
    if (workers == 1) {
        work();
    } else {
        std::vector<std::thread> pool;
        for (int w = 0; w < workers; ++w)
            pool.emplace_back([&work]() {
                insideWorker = true;
                work();
            });
        for (auto& t : pool) t.join();
    }
    if (error) std::rethrow_exception(error);
    if (context) context->throwIfCancelled();
}

}  // namespace nurbs_atlas
