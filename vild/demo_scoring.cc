#include "vild/demo_scoring.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "vild/demonstrations.h"
#include "vild/error.h"
#include "vild/reward_function.h"
#include "vild/stats.h"
#include "vild/transition.h"

namespace vild {

namespace {

// rows [begin, begin + n) of a row-major array, without a copy (the rewards only read them)
at::Tensor rows_of(const std::vector<float>& data, int64_t begin, int64_t n, int64_t width) {
  return at::from_blob(const_cast<float*>(data.data()) + begin * width, {n, width}, at::kFloat);
}

}  // namespace

DemoScoring score_demonstrators(RewardFunction& reward, const Demonstrations& demos,
                                int64_t chunk_rows) {
  VILD_CHECK(demos.rows() > 0, "score_demonstrators: the demonstration set is empty");
  VILD_CHECK(chunk_rows > 0, "score_demonstrators: chunk_rows must be > 0, got ", chunk_rows);
  c10::NoGradGuard no_grad;
  const int64_t n = demos.rows(), ds = demos.obs_dim(), da = demos.act_dim();
  const std::vector<float> next = demos.next_states(), valid = demos.next_state_valid();
  const std::vector<int64_t>& ids = demos.demonstrator_ids();
  std::vector<double> r(static_cast<size_t>(n));
  for (int64_t b = 0; b < n; b += chunk_rows) {
    const int64_t m = std::min(chunk_rows, n - b);
    TransitionBatch batch;
    batch.obs = rows_of(demos.states(), b, m, ds);
    batch.act = rows_of(demos.actions(), b, m, da);
    batch.next_obs = rows_of(next, b, m, ds);
    batch.reward = at::zeros({m}, at::kFloat);
    batch.terminated = at::zeros({m}, at::kFloat);
    // an episode's last row has no recorded next state (next_obs repeats the state): a cut
    batch.truncated = 1.0 - rows_of(valid, b, m, 1).reshape({m});
    batch.ids = at::from_blob(const_cast<int64_t*>(ids.data()) + b, {m}, at::kLong);
    const at::Tensor out = reward.reward(batch).to(at::kDouble).contiguous().reshape({-1});
    VILD_CHECK(out.numel() == m, "score_demonstrators: the reward gave ", out.numel(),
               " values for a batch of ", m, " rows, expected one per row");
    std::copy(out.data_ptr<double>(), out.data_ptr<double>() + m, r.begin() + b);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  DemoScoring s;
  std::vector<double> means, returns, neg_noise;
  for (DemoInfo& info : summarize(demos)) {
    const Demonstrator& d = demos.demonstrator(info.k);
    DemonstratorScore e;
    double sum = 0;
    for (int64_t i = d.row_begin; i < d.row_end; ++i) sum += r[static_cast<size_t>(i)];
    e.reward_mean = d.rows() > 0 ? sum / d.rows() : nan;
    double ss = 0;
    for (int64_t i = d.row_begin; i < d.row_end; ++i) {
      const double dv = r[static_cast<size_t>(i)] - e.reward_mean;
      ss += dv * dv;
    }
    e.reward_sd = d.rows() > 0 ? std::sqrt(ss / d.rows()) : nan;
    means.push_back(e.reward_mean);
    returns.push_back(info.mean_return);
    neg_noise.push_back(-info.noise_level);
    e.info = std::move(info);
    s.demonstrators.push_back(std::move(e));
  }
  s.spearman_return = spearman(means, returns);
  s.spearman_noise = spearman(means, neg_noise);
  return s;
}

}  // namespace vild
