// tools/cli/train_options.h: the options of `vild train` (shared with `vild eval`)
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "algorithms/il/factory.h"
#include "algorithms/rl/factory.h"
#include "vild/train_loop.h"

namespace CLI {
class App;
}

namespace vild::cli {

struct TrainOptions {
  TrainConfig loop;
  std::string algo = "sac";
  std::string out;
  std::string resume;
  int torch_threads = 1;
  int64_t steps = 0;  // 0 = the reference's default for the algorithm (5M on-policy, 1M SAC)
  algo::RlConfigs rl;
  // imitation (--method other than rl)
  std::string method = "rl";
  std::vector<std::string> demos;  // files, directories or glob patterns
  bool demo_per_episode = false;   // every episode its own demonstrator (the paper's K = n case)
  algo::IlConfigs il;
};

/// a finished or interrupted run: its options and its trainer with the checkpoint's weights
struct LoadedRun {
  std::shared_ptr<TrainOptions> options;
  std::unique_ptr<RlTrainer> trainer;
  int64_t steps = 0;
  std::string checkpoint;
  /// InfoGAIL: the policy acts on [s, one-hot(c)] with K = context_dim contexts (0 otherwise);
  /// best_context is summary.json's (the paper's "InfoGAIL (best)"), -1 before the run ended
  int64_t context_dim = 0;
  int64_t best_context = -1;
};
/// the context a command uses for a context-conditioned run: `requested` if >= 0 (checked
/// against [0, K)), else the run's best context; throws naming `flag` when neither is there.
/// For other runs `requested` must be -1 and the result is -1.
int64_t resolve_context(const LoadedRun& run, int64_t requested, const std::string& flag);
/// loads `<run>/config.toml` and the trainer of a checkpoint (a run dir or <run>/checkpoints/latest.pt)
LoadedRun load_run(const std::string& checkpoint);

/// registers every option of TrainOptions on `cmd` (trainer options as --trpo.*, --ppo.*, --sac.*)
void add_train_options(CLI::App& cmd, TrainOptions& o);
/// fills derived values (default steps, SAC warm-up into the loop) and validates
void finalize_train_options(TrainOptions& o);

}  // namespace vild::cli
