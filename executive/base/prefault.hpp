#pragma once
// Start-up helper for the real-time rule "no page fault in step()": memory reserved in
// configure() is written there once, so its pages exist before the first step. This backs
// the whole pages of [data, data + size) in one system call first, so that the writing
// takes no fault per 4 KiB page (cheaper than faulting page by page; docs/flight.md,
// "Start-up", has the figure). Best effort: on a kernel without
// MADV_POPULATE_WRITE (< 5.14) the caller's writes fault the pages in as before.
// Call it on memory you are about to write anyway; it does not replace the writing.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>

namespace kestrel {

inline void populate_pages(const void* data, std::size_t size) {
#ifdef MADV_POPULATE_WRITE
  const auto page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t lo = (begin + page - 1) & ~(page - 1), hi = (begin + size) & ~(page - 1);
  if (hi > lo) (void)madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_POPULATE_WRITE);
#else
  (void)data;
  (void)size;
#endif
}

}  // namespace kestrel
