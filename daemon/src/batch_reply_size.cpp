#include "batch_reply_size.hpp"

#include <algorithm>

namespace hgpd {

size_t batch_response_bytes(const RequestView& view, int32_t n_modes) {
  return batch_reply_bytes(size_t(view.n_candidates), size_t(view.horizon) + 1, size_t(view.n_x), size_t(n_modes),
                           view.reply_mode, view.cost_per_step);
}

size_t batch_reply_capacity(const RequestLimits& limits) {
  const size_t cost = batch_reply_bytes(size_t(kMaxCandidates), size_t(limits.max_horizon) + 1, size_t(limits.n_x),
                                        size_t(limits.n_modes), kReplyCost, true);
  return std::max(cost, max_response_bytes(limits.n_x, limits.max_horizon, limits.max_components));
}

int32_t max_moment_candidates(const RequestLimits& limits) {
  const size_t one = batch_reply_bytes(1, size_t(limits.max_horizon) + 1, size_t(limits.n_x), size_t(limits.n_modes),
                                       kReplyMoments, false) -
                     batch_reply_bytes(0, 0, 0, 0, kReplyMoments, false);
  return int32_t(std::max<size_t>(1, std::min<size_t>(size_t(kMaxCandidates), batch_reply_capacity(limits) / one)));
}

}  // namespace hgpd
