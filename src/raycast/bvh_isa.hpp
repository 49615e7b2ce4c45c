// The instruction sets of the BVH's traversal (private to src/raycast; for tests and
// benchmarks that compare them or say which one ran).
#pragma once

namespace aimpath::raycast::detail {

/// The instruction set of the BVH's box test: plain C++, SSE (two 4-lane halves of a
/// node, the x86-64 baseline), AVX2 (8 lanes at once) or AVX-512 (AVX-512F/VL/BW/DQ: the
/// AVX2 box test, and the leaf's corners picked out of whole vertices by permutes, without
/// gathers); the widest the CPU has is chosen at run time. All cull the same boxes and
/// make the same double operations, so hits never depend on it.
enum class BvhIsa { kScalar, kSse, kAvx2, kAvx512 };

/// Uses isa from now on in every Bvh (set it with no rays in flight). Returns false,
/// changing nothing, when this CPU or build lacks it (AVX2 needs x86-64, GCC, and a CPU
/// with AVX2 and FMA; AVX-512 these and AVX-512F/VL/BW/DQ).
bool force_bvh_isa(BvhIsa isa);
/// The box test in use, and the one chosen at start-up.
BvhIsa bvh_isa();
BvhIsa best_bvh_isa();

}  // namespace aimpath::raycast::detail
