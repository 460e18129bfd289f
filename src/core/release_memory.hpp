#pragma once
// Internal. release_free_memory: hands the pages of freed heap memory back to the operating
// system, where the C library can (glibc's malloc_trim; elsewhere a no-op).
//
// Why (peak RSS; docs/PERFORMANCE.md, "Memory"): a tree build frees one level of FilterSteps at once (about 84 MB at
// the paper's settings), in 24 / 12 KB blocks between the tree nodes' small vectors, which stay.
// glibc keeps those pages resident; the larger blocks that come later (a checkpoint's payload,
// the simplified path's scratch) cannot reuse the fragmented holes and take new pages, so the
// process's peak would be the trees' plateau plus whatever follows. Trimming once after the
// characterization's build costs milliseconds and changes no value. Not after every build: a
// planner builds trees at every step, and the pages a trim hands back are faulted in again by the
// next build.
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace ploss::detail {

inline void release_free_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace ploss::detail
