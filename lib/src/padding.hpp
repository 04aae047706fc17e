// padding.hpp - the one padding rule of the kernels' arrays: a count of points, inducing
// points or outputs rounded up to whole vectors of every path (8 doubles: one AVX-512
// vector, two AVX2, four SSE2), so that loops run at any path's width without tails.
#pragma once

namespace hgp {

constexpr int kPadLanes = 8;

// static: each kernel object keeps its own copy, no shared inline one (kernel_table.hpp).
static constexpr int padded_points(int count) { return (count + kPadLanes - 1) / kPadLanes * kPadLanes; }

}  // namespace hgp
