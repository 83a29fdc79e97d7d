// The progress and cancel callback of long calls (render, the thread pool's loops).
#pragma once

#include <functional>

namespace celbound {

// Called on the calling thread every few milliseconds with the fraction of work done; returns false to
// cancel. It is never called from a worker thread.
using PollFn = std::function<bool(double fraction_done)>;

// The poll of a part of a call that spans [begin, end] of its fractions (none without a poll). It refers
// to `poll`, which must outlive it.
inline PollFn poll_slice(const PollFn& poll, double begin, double end) {
    if (!poll) return {};
    return [&poll, begin, end](double f) { return poll(begin + (end - begin) * f); };
}

}  // namespace celbound
