#pragma once
// Keeps per-pair buffers (a 512x512 eye is 512 KiB of uint16, a cached projection 1 MiB of float) on
// malloc's heap, where a freed one is reused by the next pair, instead of fresh mmap'd pages.
//
// Why (measured): glibc serves blocks over M_MMAP_THRESHOLD (128 KiB at start) with mmap, and raises
// the threshold only after the process frees such a block of at most 32 MiB. The phantom generator
// happens to do that and the NRRD loader does not, so with a 512x512x108 NRRD volume every pair paid
// for ~256 first-touch page faults (expensive in a VM): a window/level-only pair took 2.5 ms on the
// GL path instead of 0.43 ms (`slabcast-render --bench-window`, same view, same machine). Fixing the
// threshold makes every backend fast with every volume, whatever ran before.
// Process-wide and idempotent; any thread may call it.

namespace slabcast::render {

void keepFrameBuffersOnHeap();

}  // namespace slabcast::render
