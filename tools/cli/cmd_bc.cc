// `vild bc`: the supervised baselines BC, Co-teaching and BC-D (reference_spec §6) on the
// demonstrations, evaluated and logged like `vild train` (the skeleton they share:
// tools/cli/run_command.h; the loop: vild/supervised_loop.h)
#include <CLI/CLI.hpp>
#include <iostream>

#include "tools/cli/cli.h"
#include "tools/cli/run_command.h"
#include "tools/cli/train_options.h"
#include "vild/seeding.h"
#include "vild/supervised_loop.h"

namespace vild::cli {

namespace {

TrainSummary train_supervised(const BcOptions& o, RunSetup& run) {
  algo::BcConfig bc = o.bc;
  bc.test_action = algo::parse_test_action(o.test_action);
  bc.seed = derive_seed(o.loop.seed, "bc");
  auto learner = algo::make_supervised_learner(o.method, algo::make_demo_tensors(run.demos), bc,
                                               o.loop.env_id);
  SupervisedConfig cfg = o.loop;
  cfg.method = o.method;
  cfg.extra_summary = run.extra_summary;
  SupervisedLoop loop(cfg, *learner, run.dir);
  const auto sum = loop.run(run.resume);
  std::cout << learner->final_report();
  return sum;
}

}  // namespace

void add_bc_command(CLI::App& app) {
  RunCommand run;
  auto o = std::make_shared<BcOptions>();
  run.add_options = [o](CLI::App& cmd) { add_bc_options(cmd, *o); };
  run.load_demos = [] { return true; };  // --demos is required
  run.build = [o](RunSetup& setup) { return train_supervised(*o, setup); };
  run.label = [o] { return o->method + " " + o->loop.env_id; };
  run.note = [o] { return ", test action " + o->test_action; };
  add_run_command(
      app, "bc",
      "Supervised baselines on the demonstrations: BC, Co-teaching, BC-D (reference_spec 6)", *o,
      o->loop, std::move(run));
}

}  // namespace vild::cli
