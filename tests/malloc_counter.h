// Counts heap allocations while g_count_mallocs is set, by interposing malloc
// (glibc; not under AddressSanitizer, which owns malloc itself). Eigen and operator
// new both allocate through malloc. Include from exactly one file per test
// executable: it defines malloc. FLEXLAB_NO_MALLOC_COUNT is defined where counting
// is not possible (tests then skip their allocation checks).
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
}  // namespace

#ifndef FLEXLAB_NO_MALLOC_COUNT
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) noexcept {
  if (g_count_mallocs) g_mallocs = g_mallocs + 1;
  return __libc_malloc(size);
}
#endif
