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
#include "vild/json_io.h"
#include "vild/run_dir.h"
#include "vild/checkpoint_file.h"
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
  torch::serialize::InputArchive ar;
  load_checkpoint_file(ar, ckpt.string());  // checksum first (vild/checkpoint_file.h)
  c10::IValue state;
  ar.read("loop_state", state);
  const Json loop_state = parse_json(state.toStringRef(), "checkpoint '" + ckpt.string() + "' (loop_state)");
  // a config.toml of `vild train` or `vild bc` (whose checkpoints say so)
  auto parse_config = [&config](auto&& add_options) {
    CLI::App app;
    add_options(app);
    app.set_config("--config");
    app.allow_config_extras(true);
    try {
      app.parse(std::vector<std::string>{config.string(), "--config"});
    } catch (const CLI::ParseError& e) {
      throw Error("cannot read '" + config.string() + "': " + e.what());
    }
  };
  LoadedRun run;
  run.options = std::make_shared<TrainOptions>();
  run.checkpoint = ckpt.string();
  if (loop_state.value("format", "") == "vild-supervised-checkpoint-1") {
    BcOptions bo;
    parse_config([&bo](CLI::App& app) { add_bc_options(app, bo); });
    TrainOptions& o = *run.options;
    o.loop.env_id = bo.loop.env_id;
    o.loop.seed = bo.loop.seed;
    o.loop.method = o.method = bo.method;
    o.algo = "supervised";
    const auto& spec = envs::env_spec(bo.loop.env_id);
    run.bc_policy = algo::make_bc_policy(spec.obs_dim, spec.act_dim, bo.bc,
                                         algo::resolve_bc_activation(bo.bc.activation, spec.id));
    run.test_action = algo::parse_test_action(bo.test_action);
    torch::serialize::InputArchive la, pa;
    ar.read("learner", la);
    la.read(bo.method == "coteaching" ? "policy1" : "policy", pa);  // Co-teaching tests net 1
    run.bc_policy->load(pa);
    if (bo.method == "bcnd") {  // the ensemble: "policy", "policy1", ... (algorithms/bc/bcnd.cc)
      run.bc_ensemble.push_back(run.bc_policy);
      for (int64_t k = 1; k < bo.bc.bcnd.ensemble; ++k) {
        auto member = algo::make_bc_policy(spec.obs_dim, spec.act_dim, bo.bc,
                                           algo::resolve_bc_activation(bo.bc.activation, spec.id));
        torch::serialize::InputArchive pk;
        la.read("policy" + std::to_string(k), pk);
        member->load(pk);
        run.bc_ensemble.push_back(member);
      }
    }
    run.steps = loop_state.at("step").get<int64_t>();
    return run;
  }
  parse_config([&run](CLI::App& app) { add_train_options(app, *run.options); });
  finalize_train_options(*run.options);
  const auto& o = *run.options;
  const auto& spec = envs::env_spec(o.loop.env_id);
  run.steps = loop_state.at("total_step").get<int64_t>();
  if (o.method == "infogail") {
    // K: the configured count, else what the loop saved (older checkpoints: the per-context means)
    if (o.il.infogail.num_contexts > 0)
      run.context_dim = o.il.infogail.num_contexts;
    else if (loop_state.contains("context_dim"))
      run.context_dim = loop_state.at("context_dim").get<int64_t>();
    else if (loop_state.contains("eval_context_means") &&
             !loop_state.at("eval_context_means").empty())
      run.context_dim =
          static_cast<int64_t>(loop_state.at("eval_context_means")[0].size());
    VILD_CHECK(run.context_dim > 0, "'", ckpt.string(), "' is an InfoGAIL run whose number of "
               "contexts is not recorded (no context_dim and no evaluation yet); expected a "
               "checkpoint written after its first evaluation");
    const fs::path summary = run_dir / "summary.json";
    if (fs::exists(summary)) {
      const Json js = read_json_file(summary.string());
      if (js.contains("best_context")) run.best_context = js.at("best_context").get<int64_t>();
    }
  }
  run.trainer = algo::make_rl_trainer(o.algo, spec.obs_dim + run.context_dim, spec.act_dim, o.rl,
                                      o.loop.seed, o.loop.bootstrap_truncation);
  torch::serialize::InputArchive tr;
  ar.read("trainer", tr);
  run.trainer->load(tr);
  return run;
}

RlTrainer::GreedyPolicy greedy_policy(LoadedRun& run) {
  if (run.bc_ensemble.size() > 1)  // BCND: the mean of the members' means
    return [ps = run.bc_ensemble, a = run.test_action](const at::Tensor& obs) mutable {
      c10::NoGradGuard no_grad;
      at::Tensor m = ps[0]->greedy_action(obs);
      for (size_t k = 1; k < ps.size(); ++k) m = m + ps[k]->greedy_action(obs);
      return algo::apply_test_action(m / static_cast<double>(ps.size()), a);
    };
  if (run.bc_policy)
    return [p = run.bc_policy, a = run.test_action](const at::Tensor& obs) mutable {
      c10::NoGradGuard no_grad;
      return algo::apply_test_action(p->greedy_action(obs), a);
    };
  return [t = run.trainer.get()](const at::Tensor& obs) { return t->act(obs, /*deterministic=*/true); };
}

int64_t resolve_context(const LoadedRun& run, int64_t requested, const std::string& flag) {
  if (run.context_dim == 0) {
    if (requested >= 0)
      throw UsageError(flag + " " + std::to_string(requested) + ": the run's method '" +
                       run.options->method + "' has no latent contexts (only InfoGAIL runs do)");
    return -1;
  }
  if (requested < 0) {
    if (run.best_context < 0)
      throw UsageError("'" + run.checkpoint + "' is an InfoGAIL run with " +
                       std::to_string(run.context_dim) + " contexts and no best context yet (its "
                       "summary.json is written when the run ends): pass " + flag + " C with C in "
                       "[0, " + std::to_string(run.context_dim - 1) + "]");
    return run.best_context;
  }
  if (requested >= run.context_dim)
    throw UsageError(flag + " " + std::to_string(requested) + ": the run has " +
                     std::to_string(run.context_dim) + " contexts, expected 0.." +
                     std::to_string(run.context_dim - 1));
  return requested;
}

void add_eval_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", "Evaluate a saved policy: M greedy episodes, true return");
  struct Opts {
    std::string env, checkpoint;
    int episodes = 10, threads = 1;
    uint64_t seed = 0;
    int64_t context = -1;
    bool json = false, stochastic = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--checkpoint", o->checkpoint, "A run directory or its checkpoints/latest.pt")->required();
  cmd->add_option("--env", o->env, "Gym id (default: the run's)");
  cmd->add_option("--episodes", o->episodes, "Episodes")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed; env i is seeded with seed + i")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Env threads")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--context", o->context,
                  "InfoGAIL: the latent context the policy acts with (default: the run's best "
                  "context, summary.json's best_context)");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->add_flag("--stochastic", o->stochastic,
                "Act with actions sampled from the policy, as in training, instead of the greedy "
                "ones (a diagnostic: the paper's protocol evaluates greedy actions)");
  cmd->callback([o] {
    set_torch_threads(1);
    auto run = load_run(o->checkpoint);
    const int64_t context = resolve_context(run, o->context, "--context");
    const std::string env = o->env.empty() ? run.options->loop.env_id : o->env;
    check_env_id("--env", env);
    if (env != run.options->loop.env_id)
      throw UsageError("--env: the checkpoint was trained on '" + run.options->loop.env_id +
                       "', not '" + env + "'");
    if (o->stochastic && !run.trainer)
      throw UsageError("--stochastic: '" + run.checkpoint + "' is a " + run.options->method +
                       " run of `vild bc`, whose policies are evaluated by their mean only; "
                       "--stochastic applies to runs of `vild train`");
    RlTrainer::GreedyPolicy policy = greedy_policy(run);
    if (o->stochastic)
      policy = [t = run.trainer.get()](const at::Tensor& obs) { return t->act(obs, false); };
    const auto r = evaluate_greedy(env, policy, o->episodes, o->seed, o->threads, context,
                                   run.context_dim);
    const char* kind = o->stochastic ? "sampled" : "greedy";
    double mean_length = 0;
    int time_limit_ends = 0;
    for (size_t i = 0; i < r.lengths.size(); ++i) {
      mean_length += r.lengths[i] / static_cast<double>(r.lengths.size());
      time_limit_ends += r.truncated[i];
    }
    if (o->json) {
      Json j = Json::object();
      j["env"] = env;
      j["algo"] = run.options->algo;
      j["checkpoint"] = run.checkpoint;
      j["training_steps"] = run.steps;
      j["episodes"] = o->episodes;
      j["seed"] = o->seed;
      j["actions"] = kind;
      if (context >= 0) {
        j["context"] = context;
        j["context_dim"] = run.context_dim;
      }
      j["mean_return"] = r.mean;
      j["se_return"] = r.se;
      j["min_return"] = r.min;
      j["max_return"] = r.max;
      j["returns"] = Json(r.returns);
      // how the episodes ended: their lengths, and which ones the time limit cut (true) rather
      // than the env's own end (a fall, a crash, a landing)
      j["mean_length"] = mean_length;
      j["time_limit_ends"] = time_limit_ends;
      j["lengths"] = Json(r.lengths);
      Json ends = Json::array();
      for (uint8_t t : r.truncated) ends.push_back(t != 0);
      j["truncated"] = ends;
      std::cout << dump_json(j) << "\n";
      return;
    }
    const std::string ctx =
        context >= 0 ? fmt::format(" context {} of {}", context, run.context_dim) : "";
    std::cout << fmt::format(
        "{} {}{} ({} training steps) | {} {} episodes | return mean {:.2f} "
        "(se {:.2f}) min {:.2f} max {:.2f} | length mean {:.1f}, {} of {} "
        "ended by the time limit\n",
        env, run.options->algo, ctx, run.steps, o->episodes, kind, r.mean, r.se, r.min, r.max,
        mean_length, time_limit_ends, o->episodes);
  });
}

}  // namespace vild::cli
