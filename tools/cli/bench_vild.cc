// the VILD benchmark behind `vild bench vild` (declared in tools/bench/bench_vild.h)
#include "tools/bench/bench_vild.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Functions.h>
#include <ATen/Parallel.h>
#include <fmt/format.h>
#include <torch/optim/adam.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "algorithms/il/vild.h"
#include "algorithms/rl/sac.h"
#include "algorithms/rl/trpo.h"
#include "tools/bench/bench_floor.h"
#include "tools/bench/bench_report.h"
#include "tools/bench/bench_timing.h"
#include "vild/error.h"
#include "vild/malloc_tuning.h"
#include "vild/reward_function.h"
#include "vild/time_account.h"
#include "vild/train_loop.h"

namespace vild::bench {

namespace {

algo::DemoTensors synthetic_demos(int64_t k, int64_t rows_per_k, int64_t ds, int64_t da) {
  algo::DemoTensors d;
  d.states = at::randn({k * rows_per_k, ds});
  d.actions = at::randn({k * rows_per_k, da});
  d.ids = at::arange(k, at::kLong).repeat_interleave(rows_per_k);
  d.num_demonstrators = k;
  for (int64_t i = 0; i < k; ++i) {
    std::vector<int64_t> r;
    for (int64_t j = 0; j < rows_per_k; ++j) r.push_back(i * rows_per_k + j);
    d.demonstrator_rows.push_back(r);
    d.true_cov.push_back(0.1 * static_cast<double>(i + 1));
    d.noise_models.push_back("normal");
  }
  return d;
}

TransitionBatch agent_batch(RlTrainer& t, int64_t n, int64_t ds) {
  TransitionBatch b;
  b.obs = at::randn({n, ds});
  b.next_obs = at::randn({n, ds});
  b.act = t.act(b.obs, false);
  b.reward = at::zeros({n});
  b.terminated = at::zeros({n});
  b.truncated = at::zeros({n});
  b.truncated[n - 1] = 1;
  return b;
}

// the median over repeats of each "time/<x>_ms" metric (the update's own parts)
struct PartTimes {
  std::vector<std::string> names;
  std::vector<std::vector<double>> samples;
  void add(const Metrics& m) {
    for (const auto& [k, v] : m) {
      if (k.rfind("time/", 0) != 0) continue;
      size_t i = std::find(names.begin(), names.end(), k) - names.begin();
      if (i == names.size()) {
        names.push_back(k);
        samples.emplace_back();
      }
      samples[i].push_back(v);
    }
  }
  double median(const std::string& k) const {
    size_t i = std::find(names.begin(), names.end(), k) - names.begin();
    if (i == names.size() || samples[i].empty()) return NAN;
    std::vector<double> v = samples[i];
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  }
};

// one Adam step over copies of `params` with gradients set (the optimiser's share of an update)
Timing adam_step_time(const std::vector<at::Tensor>& params, int warmup, int reps) {
  std::vector<at::Tensor> copies;
  for (const auto& p : params) {
    at::Tensor c = p.detach().clone().set_requires_grad(true);
    c.mutable_grad() = at::randn_like(c);
    copies.push_back(c);
  }
  torch::optim::Adam adam(copies, torch::optim::AdamOptions(1e-4));
  return time_it([&] { adam.step(); }, warmup, reps);
}

std::vector<at::Tensor> cat_params(std::initializer_list<std::vector<at::Tensor>> lists) {
  std::vector<at::Tensor> all;
  for (const auto& l : lists) all.insert(all.end(), l.begin(), l.end());
  return all;
}

void time_on_policy(BenchReport& out, int threads, bool breakdown) {
  const int64_t max_steps = 5000000;
  algo::TrpoConfig tc;
  tc.update_threads = threads;
  algo::Trpo trpo(17, 6, tc);
  algo::IlCommonConfig common;
  algo::Vild vild(synthetic_demos(10, 1000, 17, 6), algo::VildConfig{}, common, "trpo",
                  "HalfCheetah-v2", max_steps);
  TransitionBatch b = agent_batch(trpo, 1000, 17);
  for (int64_t step : {int64_t{0}, max_steps}) {
    const bool early = step == 0;
    const std::string phase = early ? "early" : "late";
    PartTimes vp, tp;
    const Timing full = time_it(
        [&] {
          for (int i = 0; i < 5; ++i) vp.add(vild.update(b, trpo, step));
          tp.add(trpo.update_batch(b, vild.reward(b.obs, b.act)));
        },
        1, 7);
    out.set("iter_vild_trpo_halfcheetah_" + phase,
            fmt::format("{} on-policy update: 5 x VILD (q_step {}) + TRPO", phase,
                        vild.q_step_at(step)),
            threads, full.median_ms);
    if (breakdown) {
      const std::string k = "iter_vild_trpo_halfcheetah_" + phase + ".";
      out.set(k + "q_psi", "5 x q_step x q_psi step", threads, 5 * vp.median("time/q_psi_ms"), true);
      out.set(k + "omega", "5 x q_step x omega step", threads, 5 * vp.median("time/omega_ms"), true);
      out.set(k + "reward", "5 x reward step (with gradient penalty)", threads,
              5 * vp.median("time/reward_ms"), true);
      for (const char* part : {"gae", "value_fit", "policy_grad", "cg", "line_search"})
        out.set(k + part, std::string("TRPO ") + part, threads,
                tp.median(std::string("time/") + part + "_ms"), true);
    }
    const Timing one = time_it([&] { vild.update(b, trpo, step); }, 1, 9);
    out.set(early ? "vild_update_d_early_q10_halfcheetah" : "vild_update_d_late_q1_halfcheetah",
            fmt::format("  one VILD update (q_step {}, 1000 agent rows)",
                        vild.q_step_at(step)),
            threads, one.median_ms);
  }
  const at::Tensor idx = algo::uniform_index(10000, 256, vild.generator());
  out.set("vild_component_update_inference", "  q_psi step (256 rows, antithetic)", threads,
          time_it([&] { vild.psi_step(idx, 1e-4); }, 3, 31).median_ms);
  out.set("vild_component_update_worker_noise", "  omega step (256 rows)", threads,
          time_it([&] { vild.omega_step(idx); }, 3, 31).median_ms);
  out.set("trpo_update_halfcheetah_1000", "  TRPO update (1000 x 17/6)", threads,
          time_it([&] { trpo.update_batch(b, b.reward); }, 1, 9).median_ms);
}

void time_off_policy(BenchReport& out, int threads, bool breakdown) {
  algo::SacConfig sc;
  sc.update_threads = threads;
  algo::Sac sac(376, 17, sc);
  algo::IlCommonConfig common;
  algo::Vild vild(synthetic_demos(10, 1000, 376, 17), algo::VildConfig{}, common, "sac",
                  "Humanoid-v2", 1000000);
  TransitionBatch b = agent_batch(sac, 256, 376);
  PartTimes vp, sp;
  TimeAccount times;
  // the training loop's schedule: SAC's forward passes beside VILD's update, SAC's steps beside
  // VILD's next q_psi and omega steps
  const Timing full = time_it(
      [&] {
        const Metrics m = off_policy_reward_and_rl_update(sac, vild, b, 1, 5000, times);
        vp.add(m);
        sp.add(m);
      },
      2, 21);
  out.set("iter_vild_sac_humanoid", "off-policy step (VILD + SAC, 256 x 376/17)", threads,
          full.median_ms);
  if (breakdown) {
    const std::string k = "iter_vild_sac_humanoid.";
    out.set(k + "q_psi", "q_psi step", threads, vp.median("time/q_psi_ms"), true);
    out.set(k + "omega", "omega step", threads, vp.median("time/omega_ms"), true);
    out.set(k + "reward", "reward step (with gradient penalty)", threads,
            vp.median("time/reward_ms"), true);
    // the penalty's share: the same reward step of a learner without it
    algo::IlCommonConfig no_gp = common;
    no_gp.gp_lambda = 0;
    algo::Vild plain(synthetic_demos(10, 1000, 376, 17), algo::VildConfig{}, no_gp, "sac",
                     "Humanoid-v2", 1000000);
    PartTimes pp;
    time_it([&] { pp.add(plain.update(b, sac, 5000)); }, 2, 21);
    out.set(k + "gradient_penalty", "  of it the gradient penalty (vs. lambda 0)", threads,
            vp.median("time/reward_ms") - pp.median("time/reward_ms"), true);
    out.set(k + "sac_forward", "SAC forward (target, critics, actor)", threads,
            sp.median("time/forward_ms"), true);
    out.set(k + "sac_critic", "SAC critic step", threads, sp.median("time/critic_ms"), true);
    out.set(k + "sac_actor", "SAC actor and alpha step", threads, sp.median("time/actor_ms"),
            true);
    const Timing adam_il = adam_step_time(
        cat_params({vild.reward_net()->parameters(), vild.posterior()->parameters(),
                    vild.noise()->parameters()}),
        3, 31);
    const Timing adam_sac =
        adam_step_time(cat_params({sac.policy()->parameters(), sac.critic()->parameters()}), 3, 31);
    out.set(k + "adam", "  of these, the Adam steps (VILD's three, SAC's two)",
            threads, adam_il.median_ms + adam_sac.median_ms, true);
  }
  out.set("vild_update_d_offpolicy_q1_humanoid", "  VILD update alone (q_step 1)", threads,
          time_it([&] { vild.update(b, sac, 5000); }, 2, 21).median_ms);
  out.set("sac_update_humanoid_256", "  SAC update alone (256 x 376/17)", threads,
          time_it([&] { sac.update_on(b, vild.reward_function()); }, 2, 21).median_ms);
}

}  // namespace

void bench_vild_updates(std::ostream& os, const BenchOptions& options) {
  const bool tuned = tune_malloc_for_tensors();
  BenchReport report("vild bench vild: VILD's updates on synthetic data of the reference's sizes "
                     "(10 demonstrators x 1000 rows)",
                     options);
  report.load_peer();
  const int threads_before = at::get_num_threads();
  const double gflops = best_sgemm_gflops();
  // matmul floors: lower bounds that no single-thread implementation beats (bench_floor.h)
  const algo::TrpoConfig tc;
  const double trpo_floor = floor_ms(
      trpo_update_macs({17, 100, 100, 6}, {17, 100, 100, 1}, 1000, tc.value_epochs, tc.cg_iters, 1),
      gflops);
  const double sac_floor = floor_ms(sac_update_macs(376, 17, {100, 100}, 256, 2), gflops);
  auto vild_floor = [&](int64_t od, int64_t ad, double agent, int q_step, bool state_std) {
    return floor_ms(vild_update_macs(od, ad, 10, {100, 100}, 256, agent, q_step, state_std), gflops);
  };
  for (int threads : options.threads) {
    // the second thread goes to the trainers' update threads (TRPO, SAC: vild::TaskPool); torch's
    // intra-op threads stay at 1, which these small tensors run fastest on (2 intra-op threads
    // measured slower in every figure)
    at::set_num_threads(1);
    at::manual_seed(0);
    time_on_policy(report, threads, options.breakdown);
    time_off_policy(report, threads, options.breakdown);
  }
  at::set_num_threads(threads_before);
  report.note(fmt::format("threads: the TRPO / SAC update threads (torch intra-op threads 1); malloc "
                          "tuning {}",
                          tuned ? "on" : "unavailable"));
  report.note(fmt::format(
      "matmul floors at this core's best sgemm ({:.1f} GFLOP/s), one thread: early on-policy "
      "update {:.1f} ms, late {:.1f} ms, off-policy step {:.2f} ms",
      gflops, 5 * vild_floor(17, 6, 1000, 10, false) + trpo_floor,
      5 * vild_floor(17, 6, 1000, 1, false) + trpo_floor,
      vild_floor(376, 17, 256, 1, true) + sac_floor));
  if (options.json)
    os << report.json();
  else
    report.print(os);
}

}  // namespace vild::bench
