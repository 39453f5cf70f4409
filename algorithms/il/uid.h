// algorithms/il/uid.h: UID (Wang et al., "Unlabeled Imperfect Demonstrations in Adversarial
// Imitation Learning", AAAI 2023; code yunke-wang/UID, a fork of the VILD authors' code). A
// GAIL discriminator trained as a positive-unlabelled (PU) classifier: the demonstrations are the
// unlabelled set, a mixture whose non-expert part looks like the agent; the agent's rows are the
// labelled "positives" of the non-expert class with the class prior alpha. With D = sigmoid(g)
// the probability of "demonstration-like" (g = f, or -f with bce_negative):
//   R_agent  = alpha E_pi[-log(1 - D)]
//   R_expert = E_demo[-log D] - alpha E_pi[-log D]        (the demonstrations' expert part)
//   loss     = R_agent + R_expert, i.e. -E_demo log D - alpha E_pi log(1 - D) + alpha E_pi log D
// and, with the non-negative correction (Kiryo et al. 2017, the authors' --nn), when the estimate
// R_expert < 0 the step is on -R_expert alone (pushing it back to 0). The reward is GAIL's
// (softplus(f) > 0, or log sigmoid(-f) < 0 with bce_negative), from the one discriminator.
#pragma once

#include <string>

#include "algorithms/il/discriminator_learner.h"

namespace CLI {
class App;
}  // namespace CLI

namespace vild::algo {

struct UidConfig {
  double alpha = 0.7;         // the class prior of the PU risk (the authors' code: 0.7)
  // the non-negative correction (the authors' --nn, which their runs do not pass). Off by default
  // since 2026-12-22: on HalfCheetah it keeps UID's reward flat over the noisy demonstrators
  // and the agent with them (6 runs, all below 0; without it 2938 on seed 1; docs/baselines.md)
  bool non_negative = false;
  double reward_clip = 0.0;   // raw logits as GAIL (the authors' clip_discriminator 0)
};

struct UidLoss {
  at::Tensor loss;           // what the optimiser minimises (with graph)
  at::Tensor risk_agent;     // alpha E_pi[-log(1 - D)]
  at::Tensor risk_expert;    // E_demo[-log D] - alpha E_pi[-log D], may be negative
  bool corrected = false;    // the non-negative correction replaced the loss by -risk_expert
};

/// the PU discriminator loss of the file comment on the logits f_real [B] (demonstrations) and
/// f_fake [N] (agent); bce_negative flips the labels (g = -f) as in GAIL
UidLoss uid_loss(const at::Tensor& f_real, const at::Tensor& f_fake, double alpha,
                 bool non_negative, bool bce_negative);

/// registers --uid.* on `cmd` (`vild train --method uid`)
void add_options(CLI::App& cmd, UidConfig& c);

class Uid final : public RewardNetLearner {
 public:
  Uid(DemoTensors demos, const UidConfig& config, const IlCommonConfig& common,
      const std::string& algo, const std::string& env_id);
  ~Uid() override;
  std::string summary_json() const override;

 protected:
  Metrics step(const at::Tensor& s_real, const at::Tensor& a_real, const TransitionBatch& agent,
               RlTrainer& trainer, int64_t total_step) override;

 private:
  UidConfig config_;
};

}  // namespace vild::algo
