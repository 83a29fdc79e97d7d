#include "base/thread_pool.hpp"

#include "celbound/errors.hpp"

#include <chrono>

namespace celbound {

ThreadPool::ThreadPool(int threads) {
    int n = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
    if (n <= 0) n = 1;
    workers_.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    work_ready_.notify_all();
    // The jthreads join on destruction.
}

void ThreadPool::worker_loop() {
    std::size_t seen_generation = 0;
    std::unique_lock lock(mutex_);
    for (;;) {
        work_ready_.wait(lock, [&] { return stopping_ || generation_ != seen_generation; });
        if (stopping_) return;
        seen_generation = generation_;
        ++active_;
        while (next_ < count_ && !cancelled_ && !error_) {
            const std::size_t i = next_++;
            lock.unlock();
            try {
                (*work_)(i);
            } catch (...) {
                lock.lock();
                if (!error_) error_ = std::current_exception();
                lock.unlock();
            }
            lock.lock();
            ++finished_;
        }
        --active_;
        if (active_ == 0) work_done_.notify_all();
    }
}

void ThreadPool::parallel_for(std::size_t count, const std::function<void(std::size_t)>& work, const PollFn& poll) {
    if (count == 0) return;
    std::unique_lock lock(mutex_);
    work_ = &work;
    count_ = count;
    next_ = 0;
    finished_ = 0;
    cancelled_ = false;
    error_ = nullptr;
    ++generation_;
    work_ready_.notify_all();
    // Wait until every item is taken and every worker that took one is done with it.
    auto all_done = [&] { return active_ == 0 && (next_ >= count_ || cancelled_ || error_); };
    while (!all_done()) {
        work_done_.wait_for(lock, std::chrono::milliseconds(10));
        if (poll && !cancelled_ && !all_done()) {
            const double fraction = static_cast<double>(finished_) / static_cast<double>(count_);
            lock.unlock();
            bool keep_going = true;
            try {
                keep_going = poll(fraction);
            } catch (...) {
                lock.lock();
                if (!error_) error_ = std::current_exception();
                continue;
            }
            lock.lock();
            if (!keep_going) cancelled_ = true;
        }
    }
    // Workers that had not woken yet for this generation must not run items later: close the range.
    next_ = count_;
    work_ = nullptr;
    if (error_) {
        std::exception_ptr e = error_;
        error_ = nullptr;
        std::rethrow_exception(e);
    }
    if (cancelled_) throw Cancelled();
}

}  // namespace celbound
