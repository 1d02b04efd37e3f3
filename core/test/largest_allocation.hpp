// Test helper: the largest single allocation a test binary made, counted by replacing the global operator
// new and delete. Include it in exactly one source file of a test binary (it defines the replacements), reset
// `g_largest_allocation` before the code under test and read it after: a test that a file cannot make the
// reader allocate more than the file can hold (docs/FORMATS.md "Sizes a file states").
//
//   g_largest_allocation = 0;
//   read_the_file(path);
//   EXPECT_LT(g_largest_allocation.load(), 64u << 20);
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
std::atomic<std::size_t> g_largest_allocation{0};

void* tracked_allocation(std::size_t n) {
  std::size_t seen = g_largest_allocation.load();
  while (n > seen && !g_largest_allocation.compare_exchange_weak(seen, n)) {
  }
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return tracked_allocation(n); }
void* operator new[](std::size_t n) { return tracked_allocation(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
