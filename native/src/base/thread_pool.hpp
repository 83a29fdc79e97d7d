// A fixed set of worker threads that run index ranges in parallel, while the calling thread waits, polls
// for progress and cancellation, and rethrows the first exception a worker raised.
#pragma once

#include "celbound/poll.hpp"

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace celbound {

class ThreadPool {
public:
    explicit ThreadPool(int threads);  // threads <= 0: one per hardware thread
    ~ThreadPool();
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    int size() const { return static_cast<int>(workers_.size()); }

    // Runs work(i) for every i in [0, count) and returns when all are done. If poll returns false, items
    // not yet started are skipped and Cancelled is thrown; a worker's exception is rethrown here.
    void parallel_for(std::size_t count, const std::function<void(std::size_t)>& work, const PollFn& poll);

private:
    void worker_loop();

    std::vector<std::jthread> workers_;
    std::mutex mutex_;
    std::condition_variable work_ready_;
    std::condition_variable work_done_;
    const std::function<void(std::size_t)>* work_ = nullptr;
    std::size_t count_ = 0;
    std::size_t next_ = 0;
    std::size_t finished_ = 0;
    std::size_t active_ = 0;
    std::size_t generation_ = 0;
    bool stopping_ = false;
    bool cancelled_ = false;
    std::exception_ptr error_;
};

}  // namespace celbound
