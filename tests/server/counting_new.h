// Heap allocations counted on the threads that ask: a test sets t_counting around the code it
// measures and reads t_allocations. Include from one file per test program (it replaces the
// global operator new). A sanitizer build keeps its own operator new: there
// SPLATCAST_COUNTS_ALLOCATIONS is 0 and the allocation tests skip.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define SPLATCAST_COUNTS_ALLOCATIONS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SPLATCAST_COUNTS_ALLOCATIONS 0
#endif
#endif
#ifndef SPLATCAST_COUNTS_ALLOCATIONS
#define SPLATCAST_COUNTS_ALLOCATIONS 1
#endif

namespace {
thread_local bool t_counting = false;
thread_local uint64_t t_allocations = 0;
}  // namespace

#if SPLATCAST_COUNTS_ALLOCATIONS
void* operator new(size_t size) {
  if (t_counting) ++t_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// (The library's operator delete frees with free(), which matches.)
#endif
