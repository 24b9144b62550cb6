// Counts heap allocations while g_count_mallocs is set, by interposing malloc,
// calloc and realloc (glibc; not under AddressSanitizer, which owns malloc itself).
// Eigen and operator new both allocate through malloc. Include from exactly one file
// per test executable: it defines them. FLEXLAB_NO_MALLOC_COUNT is defined where
// counting is not possible (tests then skip their allocation checks).
// g_count_mallocs/g_mallocs count every thread's allocations; t_count_mallocs/
// t_mallocs only the calling thread's (another thread — a rig emulator, a server —
// may allocate meanwhile).
#pragma once

#include <cstddef>

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FLEXLAB_NO_MALLOC_COUNT
#endif
#endif
#else
#define FLEXLAB_NO_MALLOC_COUNT
#endif

namespace {
volatile bool g_count_mallocs = false;
volatile long g_mallocs = 0;
// Per thread: constant-initialised, so reading them in malloc needs no allocation.
thread_local bool t_count_mallocs = false;
thread_local long t_mallocs = 0;

inline void count_malloc() {
  if (g_count_mallocs) g_mallocs = g_mallocs + 1;
  if (t_count_mallocs) ++t_mallocs;
}
}  // namespace

#ifndef FLEXLAB_NO_MALLOC_COUNT
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* __libc_calloc(std::size_t n, std::size_t size);
extern "C" void* __libc_realloc(void* p, std::size_t size);
extern "C" void* malloc(std::size_t size) noexcept {
  count_malloc();
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t n, std::size_t size) noexcept {
  count_malloc();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t size) noexcept {
  count_malloc();
  return __libc_realloc(p, size);
}
#endif
