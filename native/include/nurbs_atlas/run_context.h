#pragma once
/// \file run_context.h
/// Progress and cancellation, passed into every long call (never global).
/// The caller polls `progress()` from another thread and calls `cancel()`;
/// the long call checks `cancelled()` between units of work and throws
/// Cancelled, leaving nothing half-built in its result.

#include <atomic>
#include <functional>
#include <string>

#include "nurbs_atlas/errors.h"

namespace nurbs_atlas {

class RunContext {
public:
    /// Worker threads for per-patch work; 0 = all cores.
    explicit RunContext(int threads = 0) : threads_(threads) {}

    void cancel() { cancelled_.store(true); }
    bool cancelled() const { return cancelled_.load(); }
    void throwIfCancelled() const {
        if (cancelled()) throw Cancelled();
    }

    /// Units of work done and in all, across stages (0..1 when total > 0).
    void setTotal(long total) { total_.store(total); }
    void advance(long n = 1) { done_.fetch_add(n); }
    double progress() const {
        const long t = total_.load();
        return t > 0 ? static_cast<double>(done_.load()) / static_cast<double>(t) : 0.0;
    }
    int threads() const { return threads_; }

    /// The stage the long call is in, for a progress display ("flattening", "charts", …):
    /// a string literal, never freed.
    void setStage(const char* name) { stage_.store(name); }
    const char* stage() const { return stage_.load(); }

private:
    int threads_ = 0;
    std::atomic<const char*> stage_{""};
    std::atomic<bool> cancelled_{false};
    std::atomic<long> total_{0}, done_{0};
};

/// Runs body(i) for i in [0, n) on `threads` workers (0 = all cores). Every i is
/// independent, so results do not depend on the thread count. Checks the context
/// for cancellation between items; rethrows the first exception a body threw. Called
/// from inside a body, it runs on that body's thread alone.
void parallelFor(int n, int threads, const RunContext* context, const std::function<void(int)>& body);

}  // namespace nurbs_atlas
