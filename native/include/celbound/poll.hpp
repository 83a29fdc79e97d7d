// The progress and cancel callback of long calls (render, the thread pool's loops).
#pragma once

#include <functional>

namespace celbound {

// Called on the calling thread every few milliseconds with the fraction of work done; returns false to
// cancel. It is never called from a worker thread.
using PollFn = std::function<bool(double fraction_done)>;

}  // namespace celbound
