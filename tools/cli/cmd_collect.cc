// `vild collect`: demonstrations of K demonstrators of diverse quality from an expert
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "envs/registry.h"
#include "tools/cli/cli.h"
#include "tools/cli/train_options.h"
#include "vild/collect.h"
#include "vild/json_io.h"
#include "vild/seeding.h"

namespace vild::cli {

void add_collect_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "collect", "Collect noisy demonstrations (one HDF5 file per noise level) from an expert");
  struct Opts {
    CollectConfig c;
    std::string expert;
    bool deterministic = false, json = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--env", o->c.env_id, "Gym id")->required();
  cmd->add_option("--expert", o->expert,
                  "A trained run (directory or checkpoints/latest.pt) or `heuristic` (Box2D envs)")
      ->required();
  cmd->add_option("--noise", o->c.noise,
                  "normal: u = a + N(0, s^2 I); sdntn: time-action dependent; gains: perturbed PD "
                  "gains of the LunarLander heuristic")
      ->check(CLI::IsMember({"normal", "sdntn", "gains"}))
      ->capture_default_str();
  cmd->add_option("--levels", o->c.levels, "Noise levels, one demonstrator each")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--pairs", o->c.pairs, "At least this many (state, action) rows per level")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--seed", o->c.seed, "Seed (the same for every level)")->capture_default_str();
  cmd->add_option("--out", o->c.out_dir, "Output directory")->required();
  cmd->add_option("--num-envs", o->c.num_envs, "Envs in the pool")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--threads", o->c.threads, "Pool threads")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--state-convention", o->c.state_convention,
                  "The state stored with a_t: s_t, or s_t+1 (the state it led to), as the authors' "
                  "LunarLander files have it")
      ->check(CLI::IsMember({std::string(kStateConventionSt), std::string(kStateConventionSt1)}))
      ->capture_default_str();
  cmd->add_flag("--deterministic", o->deterministic, "Greedy expert actions (default: stochastic, as the reference)");
  cmd->add_flag("--json", o->json, "Print one JSON array (one object per level)");
  cmd->callback([o] {
    check_env_id("--env", o->c.env_id);
    set_torch_threads(1);
    o->c.progress = !o->json;
    std::vector<CollectedLevel> levels;
    if (o->expert == "heuristic") {
      auto expert = make_heuristic_expert(o->c.env_id, o->c.num_envs);
      levels = collect_demonstrations(o->c, *expert);
    } else {
      auto run = load_run(o->expert);
      if (!run.trainer)
        throw UsageError("--expert: '" + o->expert + "' is a `vild bc` run; collecting from it "
                         "is not supported (export it with `vild export` to run it elsewhere)");
      if (run.context_dim > 0)
        throw UsageError("--expert: '" + o->expert + "' is an InfoGAIL run (its policy acts on "
                         "[s, one-hot(c)]); collecting from it is not supported: evaluate one "
                         "context with `vild eval --context C` instead");
      if (run.options->loop.env_id != o->c.env_id)
        throw UsageError("--expert: the run was trained on '" + run.options->loop.env_id +
                         "', not '" + o->c.env_id + "'");
      auto expert = make_trainer_expert(
          *run.trainer, o->deterministic,
          fmt::format("{} {} steps ({}){}", run.options->algo, run.steps, run.checkpoint,
                      o->deterministic ? " greedy" : " stochastic"));
      levels = collect_demonstrations(o->c, *expert);
    }
    if (o->json) {
      Json out = Json::array();
      for (const auto& l : levels) {
        Json j = Json::object();
        j["level"] = l.level;
        j["path"] = l.path;
        j["rows"] = l.rows;
        j["episodes"] = l.episodes;
        j["mean_return"] = l.mean_return;
        out.push_back(j);
      }
      std::cout << dump_json(out, 2) << "\n";
    } else {
      for (const auto& l : levels)
        std::cout << fmt::format("{:<60} level {:5.2f}  rows {:6}  episodes {:4}  mean return {:9.2f}\n",
                                 l.path, l.level, l.rows, l.episodes, l.mean_return);
    }
  });
}

}  // namespace vild::cli
