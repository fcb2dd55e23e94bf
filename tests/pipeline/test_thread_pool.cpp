// ThreadPool (service/runtime/thread_pool.hpp): the service's threads for core's loops, and the
// rule that core starts, spins or sleeps on none of its own (issue 14).

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "service/runtime/thread_pool.hpp"

namespace splatmap {
namespace {

TEST(ThreadPool, RunsEachChunkOnceChunkCOnWorkerC) {
  ThreadPool pool(4);
  EXPECT_EQ(pool.concurrency(), 4);
  for (int chunks = 1; chunks <= 4; ++chunks) {
    std::vector<std::thread::id> ran(4);
    std::vector<int> calls(4, 0);
    struct Ctx {
      std::vector<std::thread::id>* ran;
      std::vector<int>* calls;
    } ctx{&ran, &calls};
    pool.run(
        chunks,
        [](void* p, int c) {
          auto& x = *static_cast<Ctx*>(p);
          (*x.ran)[static_cast<size_t>(c)] = std::this_thread::get_id();
          ++(*x.calls)[static_cast<size_t>(c)];
        },
        &ctx);
    std::set<std::thread::id> threads;
    for (int c = 0; c < 4; ++c) {
      EXPECT_EQ(calls[static_cast<size_t>(c)], c < chunks ? 1 : 0) << chunks << " chunks";
      if (c < chunks) threads.insert(ran[static_cast<size_t>(c)]);
    }
    EXPECT_EQ(threads.size(), static_cast<size_t>(chunks));
    EXPECT_EQ(ran[0], std::this_thread::get_id());  // chunk 0 on the caller
  }
}

TEST(ThreadPool, LoopsCoverEveryIndexOnceBackToBackAndAfterTheWorkersSlept) {
  ThreadPool pool(3);
  std::vector<std::atomic<int>> hits(1000);
  for (int round = 0; round < 2000; ++round) {
    // Every 100th round the workers have gone to sleep on the condition variable first.
    if (round % 100 == 99) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const int64_t n = round % 7 == 0 ? 2 : 1000;  // fewer items than threads too
    if (round % 2 == 0) {
      parallel_for(pool, n, [&](int64_t i) { hits[static_cast<size_t>(i)].fetch_add(1); });
    } else {
      for_each_dynamic(pool, n, [&](int64_t i, int worker) {
        EXPECT_LT(worker, 3);
        hits[static_cast<size_t>(i)].fetch_add(1);
      });
    }
  }
  int64_t expected_small = 0, expected_big = 0;
  for (int round = 0; round < 2000; ++round) (round % 7 == 0 ? expected_small : expected_big)++;
  for (size_t i = 0; i < hits.size(); ++i) {
    ASSERT_EQ(hits[i].load(), expected_big + (i < 2 ? expected_small : 0)) << "index " << i;
  }
}

TEST(ThreadPool, ChunkBoundariesAreTheSerialExecutorsOfTheSameConcurrency) {
  ThreadPool pool(3);
  SerialExecutor serial3(3);
  for (int64_t n : {1, 2, 3, 10, 1001}) {
    std::vector<std::pair<int64_t, int64_t>> a(3, {-1, -1}), b(3, {-1, -1});
    for_chunks(pool, n, [&](int64_t lo, int64_t hi, int c) {
      a[static_cast<size_t>(c)] = {lo, hi};
    });
    for_chunks(serial3, n, [&](int64_t lo, int64_t hi, int c) {
      b[static_cast<size_t>(c)] = {lo, hi};
    });
    EXPECT_EQ(a, b) << n;
  }
}

TEST(ThreadPool, OneThreadRunsOnTheCallerAndStartsNoWorker) {
  ThreadPool pool(1);
  std::thread::id ran;
  parallel_for(pool, 5, [&](int64_t) { ran = std::this_thread::get_id(); });
  EXPECT_EQ(ran, std::this_thread::get_id());
  ThreadPool clamped(0);
  EXPECT_EQ(clamped.concurrency(), 1);
}

TEST(CoreThreads, CoreStartsNoThreadAndNeverSpinsOrSleeps) {
  // Core's loops run on the Executor the service gives (core/common/executor.hpp).
  const std::regex banned(R"(std::thread|std::jthread|std::async|this_thread|pthread_|<thread>)");
  int files = 0;
  for (const auto& e :
       std::filesystem::recursive_directory_iterator(SPLATMAP_TEST_SOURCE_DIR "/../core")) {
    const std::string ext = e.path().extension().string();
    if (ext != ".cpp" && ext != ".hpp") continue;
    ++files;
    std::ifstream in(e.path());
    std::stringstream text;
    text << in.rdbuf();
    const std::string s = text.str();
    std::smatch m;
    EXPECT_FALSE(std::regex_search(s, m, banned)) << e.path() << " uses " << m.str();
  }
  EXPECT_GT(files, 50);
}

}  // namespace
}  // namespace splatmap
