#include "aimpath/core/huge_pages.hpp"

#include <cstdint>
#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace aimpath {

void advise_huge_pages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = kHugePageBytes;
  const auto begin = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

namespace {
constexpr std::size_t kHugeBytes = kHugePageBytes;
std::size_t whole_huge_pages(std::size_t bytes) { return (bytes + kHugeBytes - 1) / kHugeBytes * kHugeBytes; }
}  // namespace

void* map_huge(std::size_t bytes) {
  const std::size_t len = whole_huge_pages(bytes);
#if defined(__linux__)
  // Map one huge page more than needed, then unmap the slack before and after the
  // 2 MiB-aligned part.
  void* raw = mmap(nullptr, len + kHugeBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) return nullptr;
  const auto start = reinterpret_cast<std::uintptr_t>(raw);
  const auto aligned = (start + kHugeBytes - 1) & ~(std::uintptr_t{kHugeBytes} - 1);
  if (aligned > start) munmap(raw, aligned - start);
  const std::uintptr_t end = start + len + kHugeBytes;
  if (end > aligned + len) munmap(reinterpret_cast<void*>(aligned + len), end - (aligned + len));
  void* p = reinterpret_cast<void*>(aligned);
  advise_huge_pages(p, len);
  return p;
#else
  return std::aligned_alloc(kHugeBytes, len);
#endif
}

void unmap_huge(void* p, std::size_t bytes) {
  if (p == nullptr) return;
#if defined(__linux__)
  munmap(p, whole_huge_pages(bytes));
#else
  (void)bytes;
  std::free(p);
#endif
}

}  // namespace aimpath
