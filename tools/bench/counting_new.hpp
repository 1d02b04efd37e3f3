// Counts every heap allocation of the program that includes it: it replaces the global operator new and
// delete, so exactly one source file of a program may include it (the mapper's allocation test, the core
// benchmark). The counters are relaxed atomics: read them around the code measured, on one thread.
//
//   #include "counting_new.hpp"
//   const long before = rehab::bench::g_allocations.load();
//   mapper.push(sample);
//   const long allocated = rehab::bench::g_allocations.load() - before;
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace rehab::bench {
inline std::atomic<long> g_allocations{0};
inline std::atomic<long> g_allocated_bytes{0};
}  // namespace rehab::bench

// Not inlined: inlined into a caller, GCC 12 sees the free() of operator delete meet the malloc() of operator
// new through make_shared's allocation and warns of a mismatched pair (-Wmismatched-new-delete), wrongly.
[[gnu::noinline]] void* operator new(std::size_t n) {
  rehab::bench::g_allocations.fetch_add(1, std::memory_order_relaxed);
  rehab::bench::g_allocated_bytes.fetch_add(static_cast<long>(n), std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
