// The thread pool: every index exactly once, exceptions rethrown, cancellation, polling on the caller.
#include "base/thread_pool.hpp"
#include "celbound/errors.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace celbound {
namespace {

TEST(ThreadPool, SizeFollowsTheRequest) {
    EXPECT_EQ(ThreadPool(1).size(), 1);
    EXPECT_EQ(ThreadPool(3).size(), 3);
    EXPECT_GE(ThreadPool(0).size(), 1);
    EXPECT_GE(ThreadPool(-2).size(), 1);
}

TEST(ThreadPool, RunsEveryIndexExactlyOnce) {
    for (int threads : {1, 2, 4}) {
        ThreadPool pool(threads);
        for (std::size_t count : {1u, 2u, 3u, 17u, 1000u, 10000u}) {
            // Many rounds on one pool: a worker that wakes late must not re-run or skip items of a round.
            for (int round = 0; round < 20; ++round) {
                std::vector<std::atomic<int>> runs(count);
                pool.parallel_for(count, [&](std::size_t i) { runs[i].fetch_add(1, std::memory_order_relaxed); }, {});
                for (std::size_t i = 0; i < count; ++i)
                    ASSERT_EQ(runs[i].load(), 1) << "threads " << threads << " count " << count << " round " << round
                                                 << " index " << i;
            }
        }
    }
}

TEST(ThreadPool, ZeroItemsCallNothing) {
    ThreadPool pool(2);
    int calls = 0, polls = 0;
    pool.parallel_for(0, [&](std::size_t) { ++calls; }, [&](double) {
        ++polls;
        return false;
    });
    EXPECT_EQ(calls, 0);
    EXPECT_EQ(polls, 0);
}

TEST(ThreadPool, UsesSeveralThreads) {
    ThreadPool pool(2);
    std::mutex m;
    std::vector<std::thread::id> ids;
    pool.parallel_for(
        200,
        [&](std::size_t) {
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
            std::lock_guard lock(m);
            if (std::find(ids.begin(), ids.end(), std::this_thread::get_id()) == ids.end())
                ids.push_back(std::this_thread::get_id());
        },
        {});
    EXPECT_EQ(ids.size(), 2u);
    EXPECT_EQ(std::find(ids.begin(), ids.end(), std::this_thread::get_id()), ids.end())
        << "work runs on the workers, not the caller";
}

TEST(ThreadPool, RethrowsAWorkersException) {
    for (int threads : {1, 3}) {
        ThreadPool pool(threads);
        std::atomic<int> ran{0};
        try {
            pool.parallel_for(
                500,
                [&](std::size_t i) {
                    ++ran;
                    if (i == 17) throw std::runtime_error("item 17 failed");
                },
                {});
            ADD_FAILURE() << "no exception";
        } catch (const std::runtime_error& e) {
            EXPECT_STREQ(e.what(), "item 17 failed");
        }
        EXPECT_GE(ran.load(), 18);
        // The pool stays usable, and the old error does not leak into the next call.
        std::atomic<int> after{0};
        EXPECT_NO_THROW(pool.parallel_for(100, [&](std::size_t) { ++after; }, {}));
        EXPECT_EQ(after.load(), 100);
    }
}

TEST(ThreadPool, OnlyTheFirstOfSeveralExceptionsReachesTheCaller) {
    ThreadPool pool(4);
    EXPECT_THROW(pool.parallel_for(
                     1000, [](std::size_t i) { throw std::out_of_range("item " + std::to_string(i)); }, {}),
                 std::out_of_range);
}

TEST(ThreadPool, CancellingPollThrowsCancelledAndSkipsTheRest) {
    ThreadPool pool(2);
    std::atomic<int> ran{0};
    const auto caller = std::this_thread::get_id();
    bool poll_off_caller = false;
    int polls = 0;
    EXPECT_THROW(pool.parallel_for(
                     2000,
                     [&](std::size_t) {
                         ++ran;
                         std::this_thread::sleep_for(std::chrono::milliseconds(1));
                     },
                     [&](double fraction) {
                         ++polls;
                         poll_off_caller = poll_off_caller || std::this_thread::get_id() != caller;
                         EXPECT_GE(fraction, 0.0);
                         EXPECT_LE(fraction, 1.0);
                         return false;
                     }),
                 Cancelled);
    EXPECT_GE(polls, 1);
    EXPECT_FALSE(poll_off_caller) << "poll must run on the calling thread";
    EXPECT_LT(ran.load(), 2000) << "items not yet started must be skipped";
    // Still usable afterwards, for the whole range.
    std::atomic<int> after{0};
    pool.parallel_for(300, [&](std::size_t) { ++after; }, [](double) { return true; });
    EXPECT_EQ(after.load(), 300);
}

TEST(ThreadPool, PollSeesGrowingFractions) {
    ThreadPool pool(2);
    std::vector<double> seen;
    pool.parallel_for(
        200, [](std::size_t) { std::this_thread::sleep_for(std::chrono::microseconds(300)); },
        [&](double f) {
            seen.push_back(f);
            return true;
        });
    ASSERT_FALSE(seen.empty());
    for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_GE(seen[i], seen[i - 1]);
    EXPECT_LE(seen.back(), 1.0);
}

TEST(ThreadPool, APollThatThrowsIsRethrown) {
    ThreadPool pool(2);
    EXPECT_THROW(pool.parallel_for(
                     1000, [](std::size_t) { std::this_thread::sleep_for(std::chrono::milliseconds(1)); },
                     [](double) -> bool { throw std::logic_error("poll failed"); }),
                 std::logic_error);
}

}  // namespace
}  // namespace celbound
