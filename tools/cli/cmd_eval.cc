// `vild eval`: evaluate a saved policy with the paper's protocol (greedy actions, M episodes)
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <torch/serialize.h>

#include "envs/registry.h"
#include "tools/cli/cli.h"
#include "tools/cli/train_options.h"
#include "vild/error.h"
#include "vild/json.h"
#include "vild/run_dir.h"
#include "vild/seeding.h"

namespace vild::cli {

namespace fs = std::filesystem;

LoadedRun load_run(const std::string& checkpoint) {
  fs::path p(checkpoint);
  fs::path ckpt;
  if (fs::is_directory(p) && fs::exists(p / "checkpoints" / "latest.pt"))
    ckpt = p / "checkpoints" / "latest.pt";
  else if (fs::is_directory(p) && fs::exists(p / "latest.pt"))
    ckpt = p / "latest.pt";
  else if (fs::is_regular_file(p))
    ckpt = p;
  else
    throw UsageError("--checkpoint: '" + checkpoint +
                     "' is not a checkpoint file or a run directory with checkpoints/latest.pt");
  const fs::path run_dir = ckpt.parent_path().parent_path();
  const fs::path config = run_dir / "config.toml";
  VILD_CHECK(fs::exists(config), "--checkpoint: no config.toml in '", run_dir.string(),
             "' (a checkpoint must stay inside its run directory: <run>/checkpoints/latest.pt)");
  LoadedRun run;
  run.options = std::make_shared<TrainOptions>();
  CLI::App app;
  add_train_options(app, *run.options);
  app.set_config("--config");
  app.allow_config_extras(true);
  try {
    app.parse(std::vector<std::string>{config.string(), "--config"});
  } catch (const CLI::ParseError& e) {
    throw Error("cannot read '" + config.string() + "': " + e.what());
  }
  finalize_train_options(*run.options);
  const auto& o = *run.options;
  if (o.method == "infogail")
    throw Error("'" + ckpt.string() + "' is an InfoGAIL run: its policy takes [s, one-hot(c)] "
                "and eval/export of context-conditioned policies is not supported; read the "
                "per-context returns (ctx_return_c*) in its progress.csv and summary.json instead");
  const auto& spec = envs::env_spec(o.loop.env_id);
  run.trainer = algo::make_rl_trainer(o.algo, spec.obs_dim, spec.act_dim, o.rl, o.loop.seed,
                                      o.loop.bootstrap_truncation);
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(ckpt.string());
  } catch (const std::exception& e) {
    throw Error("cannot read checkpoint '" + ckpt.string() + "' (corrupt or truncated?): " +
                std::string(e.what()).substr(0, 200));
  }
  torch::serialize::InputArchive tr;
  ar.read("trainer", tr);
  run.trainer->load(tr);
  c10::IValue state;
  ar.read("loop_state", state);
  run.steps = Json::parse(state.toStringRef()).at("total_step").as_int();
  run.checkpoint = ckpt.string();
  return run;
}

void add_eval_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", "Evaluate a saved policy: M greedy episodes, true return");
  struct Opts {
    std::string env, checkpoint;
    int episodes = 10, threads = 1;
    uint64_t seed = 0;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--checkpoint", o->checkpoint, "A run directory or its checkpoints/latest.pt")->required();
  cmd->add_option("--env", o->env, "Gym id (default: the run's)");
  cmd->add_option("--episodes", o->episodes, "Episodes")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed; env i is seeded with seed + i")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Env threads")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback([o] {
    set_torch_threads(1);
    auto run = load_run(o->checkpoint);
    const std::string env = o->env.empty() ? run.options->loop.env_id : o->env;
    check_env_id("--env", env);
    if (env != run.options->loop.env_id)
      throw UsageError("--env: the checkpoint was trained on '" + run.options->loop.env_id +
                       "', not '" + env + "'");
    const auto r = evaluate_policy(env, *run.trainer, o->episodes, o->seed, o->threads);
    if (o->json) {
      Json j = Json::object();
      j.set("env", env).set("algo", run.options->algo).set("checkpoint", run.checkpoint);
      j.set("training_steps", run.steps).set("episodes", o->episodes).set("seed", o->seed);
      j.set("mean_return", r.mean).set("se_return", r.se).set("min_return", r.min);
      j.set("max_return", r.max).set("returns", Json::array_of(r.returns));
      std::cout << j.dump() << "\n";
      return;
    }
    std::cout << fmt::format("{} {} ({} training steps) | {} greedy episodes | return mean {:.2f} "
                             "(se {:.2f}) min {:.2f} max {:.2f}\n",
                             env, run.options->algo, run.steps, o->episodes, r.mean, r.se, r.min,
                             r.max);
  });
}

}  // namespace vild::cli
