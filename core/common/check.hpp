#pragma once
// Programmer-error checks (channel 1 of CONVENTIONS.md "Errors"): abort with file:line.
// Expected outcomes (bad input, lost tracking) are returned as values instead; see status.hpp.

#include <cstdio>
#include <cstdlib>

namespace splatmap::detail {
[[noreturn]] inline void check_failed(const char* cond, const char* msg, const char* file,
                                      int line) {
  std::fprintf(stderr, "SPLATMAP_CHECK(%s) failed at %s:%d: %s\n", cond, file, line, msg);
  std::abort();
}
}  // namespace splatmap::detail

#define SPLATMAP_CHECK(cond, msg)                                                  \
  do {                                                                             \
    if (!(cond)) ::splatmap::detail::check_failed(#cond, msg, __FILE__, __LINE__); \
  } while (0)
