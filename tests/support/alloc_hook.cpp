// glibc malloc replacement that counts (alloc_hook.hpp). glibc documents replacing malloc, free,
// calloc, realloc and the aligned functions together; the originals stay reachable as __libc_*.

#include "tests/support/alloc_hook.hpp"

#include <execinfo.h>
#include <unistd.h>

#include <atomic>
#include <cstddef>

extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t n, size_t size);
void* __libc_realloc(void* p, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
void __libc_free(void* p);
}

namespace {

std::atomic<int64_t> g_allocations{0};
std::atomic<bool> g_counting{false};
std::atomic<int> g_trace{0};
thread_local bool t_in_trace = false;
thread_local bool t_counting = false;

void counted() {
  if (!t_counting && !g_counting.load(std::memory_order_relaxed)) return;
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (g_trace.load(std::memory_order_relaxed) > 0 && !t_in_trace) {
    t_in_trace = true;  // backtrace() may allocate on its first call
    if (g_trace.fetch_sub(1) > 0) {
      void* frames[24];
      const int n = backtrace(frames, 24);
      static const char kSep[] = "---- allocation\n";
      (void)!write(2, kSep, sizeof(kSep) - 1);
      backtrace_symbols_fd(frames, n, 2);
    }
    t_in_trace = false;
  }
}

}  // namespace

extern "C" {
void* malloc(size_t size) {
  counted();
  return __libc_malloc(size);
}
void* calloc(size_t n, size_t size) {
  counted();
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t size) {
  counted();
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
void* memalign(size_t alignment, size_t size) {
  counted();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) {
  counted();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) {
  counted();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}

namespace splatmap::test {

int64_t allocations() { return g_allocations.load(); }
void count_allocations(bool on) { g_counting.store(on); }
void count_thread_allocations(bool on) { t_counting = on; }
void trace_allocations(int n) {
  void* warm[1];
  backtrace(warm, 1);  // loads the unwinder now, not inside a counted allocation
  g_trace.store(n);
}

}  // namespace splatmap::test
