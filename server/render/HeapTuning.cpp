#include "render/HeapTuning.hpp"

#include <mutex>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace slabcast::render {

void keepFrameBuffersOnHeap() {
#if defined(__GLIBC__)
    static std::once_flag once;
    std::call_once(once, [] {
        // Blocks up to 32 MiB (a 4096x4096 16-bit eye) come from the heap; whole volumes above it
        // are still mmap'd and so go back to the system when freed. Setting the threshold turns
        // glibc's dynamic adjustment off, which would also set the trim threshold, so set that too:
        // a freed pair at the top of the heap is kept for the next one rather than trimmed.
        mallopt(M_MMAP_THRESHOLD, 32 << 20);
        mallopt(M_TRIM_THRESHOLD, 64 << 20);
    });
#endif
}

}  // namespace slabcast::render
