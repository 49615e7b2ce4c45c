// Transparent huge pages for large arrays written once (a mesh, its normals, sort keys).
// Backed by 2 MiB pages, such memory faults 512 times less often than in 4 KiB pages,
// which matters where a first touch is dear (virtual machines; docs/performance.md).
#pragma once

#include <cstddef>
#include <vector>

namespace aimpath {

/// Advises the kernel to back the 2 MiB-aligned part of [p, p + bytes) with transparent
/// huge pages (Linux madvise(MADV_HUGEPAGE); nothing elsewhere, or where the part is
/// empty). Advice only: it never fails and never changes the memory's contents.
void advise_huge_pages(void* p, std::size_t bytes);

/// A block of at least `bytes` (> 0), 2 MiB-aligned and advised as above, mapped from the
/// kernel directly (Linux mmap; elsewhere aligned_alloc): fresh zeroed pages, whatever
/// state the malloc arena is in (a fork's copy-on-write pages, a heap that grows over
/// repeated builds, mallopt settings). nullptr when there is no memory. Free it with
/// unmap_huge(p, bytes), the same bytes.
void* map_huge(std::size_t bytes);
void unmap_huge(void* p, std::size_t bytes);

/// The size of a transparent huge page (x86-64 Linux).
inline constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;

/// Below this a vector gets no advice (it cannot hold a whole aligned huge page).
inline constexpr std::size_t kHugePageAdviceMin = kHugePageBytes;

/// v.reserve(n), then advise_huge_pages on v's buffer when it is at least
/// kHugePageAdviceMin bytes. Call it before the new elements are first written.
template <class T, class A>
void reserve_huge(std::vector<T, A>& v, std::size_t n) {
  v.reserve(n);
  const std::size_t bytes = v.capacity() * sizeof(T);
  if (bytes >= kHugePageAdviceMin) advise_huge_pages(v.data(), bytes);
}

}  // namespace aimpath
