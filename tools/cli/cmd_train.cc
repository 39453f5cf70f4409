// `vild train`: RL (and, with --method, imitation) on the env pool, logged to a run directory
// (the skeleton it shares with `vild bc`: tools/cli/run_command.h)
#include <CLI/CLI.hpp>
#include <iostream>

#include "envs/registry.h"
#include "tools/cli/cli.h"
#include "tools/cli/run_command.h"
#include "tools/cli/train_options.h"
#include "vild/reward_learner.h"
#include "vild/seeding.h"

namespace vild::cli {

namespace {

TrainSummary train(const TrainOptions& o, RunSetup& run) {
  const auto& spec = envs::env_spec(o.loop.env_id);
  const bool imitation = o.method != "rl";
  // InfoGAIL's policy sees [s, one-hot(c)] (spec §4.8)
  const int contexts = imitation ? algo::il_context_dim(o.method, o.il, run.demos) : 0;
  auto trainer = algo::make_rl_trainer(o.algo, spec.obs_dim + contexts, spec.act_dim, o.rl,
                                       o.loop.seed, o.loop.bootstrap_truncation);
  TrainConfig cfg = o.loop;
  cfg.method = o.method;
  cfg.extra_summary = run.extra_summary;
  std::unique_ptr<RewardLearner> learner;
  if (imitation) {
    algo::IlContext ctx;
    ctx.demos = &run.demos;
    ctx.spec = &spec;
    ctx.algo = o.algo;
    ctx.trainer = trainer.get();
    ctx.max_steps = cfg.steps;
    ctx.seed = derive_seed(o.loop.seed, "imitation");
    learner = algo::make_reward_learner(o.method, o.il, ctx);
  }
  TrainLoop loop(cfg, *trainer, learner.get(), run.dir);
  const auto sum = loop.run(run.resume);
  if (learner) std::cout << learner->final_report();
  return sum;
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  RunCommand run;
  run.add_options = [o](CLI::App& cmd) { add_train_options(cmd, *o); };
  run.load_demos = [o] { return o->method != "rl"; };
  run.finalize = [o] { finalize_train_options(*o); };
  run.build = [o](RunSetup& setup) { return train(*o, setup); };
  run.label = [o] {
    return (o->method == "rl" ? "" : o->method + " + ") + o->algo + " " + o->loop.env_id;
  };
  add_run_command(app, "train",
                  "Train a policy: RL with the env's reward, or imitation (--method) from --demos",
                  *o, o->loop, std::move(run));
}

}  // namespace vild::cli
