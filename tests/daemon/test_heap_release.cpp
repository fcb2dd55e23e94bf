// release_free_heap (service/daemon/daemon_state.hpp): the pages a worker thread's malloc arena
// kept after freeing go back to the system, so the daemon's RSS follows what is in use (issue 14
// soak: without it RSS grew 34 % in an hour with the heap in use flat).

#include <gtest/gtest.h>

#include <cstring>
#include <thread>
#include <vector>

#include "service/daemon/daemon_state.hpp"

namespace splatmap {
namespace {

char* volatile escape = nullptr;

// configure_heap: once glibc has freed a large mapped block its threshold rises to that block's
// size, and later blocks below it come from the arena, which keeps their pages (until a
// malloc_trim, every 5 s in the daemon). With the threshold fixed they go back when freed.
// First in this file: a block another test freed into an arena would be reused from there.
TEST(HeapRelease, FreedLargeBlocksLeaveTheResidentSetAtOnce) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "configure_heap is a no-op without glibc malloc";
#endif
  configure_heap();
  constexpr size_t kRaise = 8u << 20;  // freeing this would raise glibc's adaptive threshold
  char* raise = static_cast<char*>(std::malloc(kRaise));
  std::memset(raise, 1, kRaise);
  escape = raise;  // else the compiler may drop the malloc/free pair
  std::free(raise);
  constexpr size_t kBlock = 1u << 20;  // a map copy's array, a keyframe image
  constexpr size_t kBlocks = 64;
  std::vector<char*> keep;  // one small block after each big one pins the arena
  const double before = resident_mib();
  double used = 0.0;
  std::thread worker([&] {
    std::vector<char*> big;
    for (size_t i = 0; i < kBlocks; ++i) {
      big.push_back(static_cast<char*>(std::malloc(kBlock)));
      std::memset(big.back(), 1, kBlock);
      keep.push_back(static_cast<char*>(std::malloc(64)));
    }
    used = resident_mib();
    for (char* p : big) std::free(p);
  });
  worker.join();
  const double held = resident_mib();
  for (char* p : keep) std::free(p);
  std::printf("  rss %.0f MiB before, %.0f with 64 MiB in use, %.0f after freeing it\n", before,
              used, held);
  // Measured: 54 MiB before, 118 in use, 54 after freeing (117 without configure_heap).
  ASSERT_GT(used - before, 50.0) << "the blocks were not resident: nothing to test";
  EXPECT_LT(held - before, 8.0) << "freed 1 MiB blocks stayed resident: the mmap threshold moved";
}

TEST(HeapRelease, FreedPagesOfAThreadsArenaLeaveTheResidentSet) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "release_free_heap is a no-op without glibc malloc";
#endif
  constexpr size_t kBlock = 64 * 1024;  // under the mmap threshold: from the arena
  constexpr size_t kBlocks = 1600;      // 100 MiB
  std::vector<char*> keep;              // one small block after every 16 big ones pins the heap
  const double before = resident_mib();
  std::thread worker([&] {
    std::vector<char*> big;
    for (size_t i = 0; i < kBlocks; ++i) {
      big.push_back(static_cast<char*>(std::malloc(kBlock)));
      std::memset(big.back(), 1, kBlock);
      if (i % 16 == 15) keep.push_back(static_cast<char*>(std::malloc(64)));
    }
    for (char* p : big) std::free(p);
  });
  worker.join();
  const double held = resident_mib();
  release_free_heap();
  const double released = resident_mib();
  for (char* p : keep) std::free(p);
  std::printf("  rss %.0f MiB before, %.0f after freeing 100 MiB, %.0f after the release\n", before,
              held, released);
  // Measured: 53 MiB before, 118 after freeing (64 of the 100 kept), 54 after the release.
  ASSERT_GT(held - before, 40.0) << "the freed blocks were already returned: nothing to test";
  EXPECT_LT(released - before, 10.0);
}

}  // namespace
}  // namespace splatmap
