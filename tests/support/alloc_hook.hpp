#pragma once
// Counts heap allocations of the whole process (every thread): malloc, calloc, realloc and the
// aligned allocators are replaced in the test binary that links alloc_hook.cpp (glibc forwards
// to __libc_*; operator new allocates through malloc). Only for test binaries built without a
// sanitizer (the sanitizers replace malloc themselves).

#include <cstdint>

namespace splatmap::test {

/// Allocations counted since the process started, while counting was on (either scope).
int64_t allocations();
/// Starts (true) or stops counting.
void count_allocations(bool on);
/// While on, the first `n` counted allocations print a backtrace to stderr (diagnosis).
void trace_allocations(int n);

/// Starts (true) or stops counting the calling thread's allocations only.
void count_thread_allocations(bool on);

/// Allocations made while it lived: of every thread, or of the calling thread only.
class AllocationWindow {
 public:
  enum class Scope { kProcess, kThisThread };
  explicit AllocationWindow(Scope scope = Scope::kProcess) : scope_(scope), start_(allocations()) {
    set(true);
  }
  ~AllocationWindow() { set(false); }
  AllocationWindow(const AllocationWindow&) = delete;
  AllocationWindow& operator=(const AllocationWindow&) = delete;
  int64_t count() const { return allocations() - start_; }

 private:
  void set(bool on) {
    if (scope_ == Scope::kProcess) {
      count_allocations(on);
    } else {
      count_thread_allocations(on);
    }
  }
  Scope scope_;
  int64_t start_;
};

}  // namespace splatmap::test
