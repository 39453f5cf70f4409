// `vild reward`: score demonstrations with a run's learned reward, per demonstrator
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <torch/serialize.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "algorithms/il/factory.h"
#include "envs/registry.h"
#include "tools/cli/cli.h"
#include "tools/cli/train_options.h"
#include "vild/checkpoint_file.h"
#include "vild/demo_scoring.h"
#include "vild/demonstrations.h"
#include "vild/error.h"
#include "vild/greedy_eval.h"
#include "vild/json_io.h"
#include "vild/seeding.h"

namespace vild::cli {

namespace {

Json number_or_null(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

std::string fixed_or_dash(double v, int digits) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : std::string("-");
}

// what a demonstrator and the agent's episodes share in the JSON
Json score_json(const DemonstratorScore& d) {
  Json e = Json::object();
  e["rows"] = d.info.rows;
  e["episodes"] = d.info.episodes;
  e["mean_return"] = number_or_null(d.info.mean_return);
  e["reward_mean"] = number_or_null(d.reward_mean);
  e["reward_sd"] = number_or_null(d.reward_sd);
  return e;
}

// one line of the table: k, file, level, rows, return, reward mean, reward sd
constexpr const char* kRow = "{:>3}  {:<44} {:>6} {:>7} {:>10} {:>12} {:>10}\n";

}  // namespace

void add_reward_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "reward",
      "Score demonstrations with a run's learned reward: its mean per demonstrator, how it "
      "ranks them against their true returns, and the run's own greedy episodes beside them");
  struct Opts {
    std::string checkpoint;
    std::vector<std::string> demos;
    int episodes = 10;
    uint64_t seed = 0;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--checkpoint", o->checkpoint,
                  "A `vild train --method ...` run directory or its checkpoints/latest.pt")
      ->required();
  cmd->add_option("--demos", o->demos,
                  "Files, directories or glob patterns to score (default: the run's own "
                  "demonstrations); the run's own are still read to rebuild its learner");
  cmd->add_option("--episodes", o->episodes,
                  "Greedy episodes of the run's policy scored beside the demonstrators (0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of those episodes; env i is seeded with seed + i")
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback([o] {
    set_torch_threads(1);
    auto run = load_run(o->checkpoint);
    const TrainOptions& opt = *run.options;
    if (!run.trainer || opt.method == "rl")
      throw UsageError("--checkpoint '" + o->checkpoint + "': a run of method '" + opt.method +
                       "' has no learned reward; expected a `vild train --method <imitation "
                       "method>` run (" +
                       fmt::format("{}", fmt::join(algo::il_methods(), ", ")) + ")");
    if (opt.method == "infogail")
      throw UsageError("--checkpoint '" + o->checkpoint +
                       "': InfoGAIL's reward depends on the "
                       "latent context of each episode, which demonstrations do not have; score "
                       "a run of another method");
    const auto& spec = envs::env_spec(opt.loop.env_id);
    DemoLoadOptions dl;
    dl.one_id_per_episode = opt.demo_per_episode;
    Demonstrations own;
    try {
      own = Demonstrations::load(opt.demos, spec, dl);
    } catch (const Error& e) {
      throw Error(std::string("the run's demonstrations (config.toml's demos) could not be read, "
                              "and the learner is rebuilt from them: ") +
                  e.what() +
                  "; put them back where the run read them, or edit the demos line of its "
                  "config.toml to where they are now");
    }
    algo::IlContext ctx;
    ctx.demos = &own;
    ctx.spec = &spec;
    ctx.algo = opt.algo;
    ctx.trainer = run.trainer.get();
    ctx.max_steps = opt.loop.steps;
    ctx.seed = derive_seed(opt.loop.seed, "imitation");
    auto learner = algo::make_reward_learner(opt.method, opt.il, ctx);
    torch::serialize::InputArchive ar, la;
    load_checkpoint_file(ar, run.checkpoint);
    ar.read("learner", la);
    learner->load(la);
    Demonstrations scored;
    if (!o->demos.empty()) scored = Demonstrations::load(o->demos, spec, dl);
    const Demonstrations& data = o->demos.empty() ? own : scored;
    const DemoScoring s = score_demonstrators(learner->reward_function(), data);
    // the policy's own greedy episodes under the same reward: where the agent stands among them
    DemonstratorScore agent;
    if (o->episodes > 0) {
      DemoFile f;
      f.path = fmt::format("agent: {} greedy episodes, seed {}", o->episodes, o->seed);
      f.data = record_greedy_episodes(opt.loop.env_id, greedy_policy(run), o->episodes, o->seed, 1);
      DemoLoadOptions al;
      al.check_env_id = false;
      const Demonstrations rows = Demonstrations::from_files({f}, al);
      agent = score_demonstrators(learner->reward_function(), rows).demonstrators.at(0);
    }
    if (o->json) {
      Json j = Json::object();
      j["method"] = opt.method;
      j["algo"] = opt.algo;
      j["env"] = opt.loop.env_id;
      j["checkpoint"] = run.checkpoint;
      j["training_steps"] = run.steps;
      j["own_demonstrations"] = o->demos.empty();
      Json list = Json::array();
      for (const auto& d : s.demonstrators) {
        Json e = score_json(d);
        e["k"] = d.info.k;
        e["file"] = d.info.path;
        e["noise_model"] = d.info.noise_model;
        e["noise_level"] = number_or_null(d.info.noise_level);
        list.push_back(e);
      }
      j["demonstrators"] = list;
      if (o->episodes > 0) {
        Json a = score_json(agent);
        a["seed"] = o->seed;
        j["agent"] = a;
      }
      j["spearman_return"] = number_or_null(s.spearman_return);
      j["spearman_noise"] = number_or_null(s.spearman_noise);
      std::cout << dump_json(j) << "\n";
      return;
    }
    std::cout << fmt::format(
        "{} + {} {} ({} training steps): the learned reward on {} "
        "demonstrators ({})\n",
        opt.method, opt.algo, opt.loop.env_id, run.steps, s.demonstrators.size(),
        o->demos.empty() ? "the run's own" : "from --demos");
    std::cout << fmt::format(fmt::runtime(kRow), "k", "file", "level", "rows", "return",
                             "reward mean", "reward sd");
    for (const auto& d : s.demonstrators)
      std::cout << fmt::format(
          fmt::runtime(kRow), d.info.k, std::filesystem::path(d.info.path).filename().string(),
          fixed_or_dash(d.info.noise_level, 2), d.info.rows, fixed_or_dash(d.info.mean_return, 1),
          fixed_or_dash(d.reward_mean, 4), fixed_or_dash(d.reward_sd, 4));
    if (o->episodes > 0)
      std::cout << fmt::format(
          fmt::runtime(kRow), "-", fmt::format("the policy (greedy episodes: {})", o->episodes),
          "-", agent.info.rows, fixed_or_dash(agent.info.mean_return, 1),
          fixed_or_dash(agent.reward_mean, 4), fixed_or_dash(agent.reward_sd, 4));
    std::cout << fmt::format(
        "Spearman(reward mean, return) {} | Spearman(reward mean, -noise "
        "level) {}\n",
        fixed_or_dash(s.spearman_return, 3), fixed_or_dash(s.spearman_noise, 3));
  });
}

}  // namespace vild::cli
