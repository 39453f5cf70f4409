// Vild::update() itself on tiny synthetic demonstrations: one update's exact parameter change,
// gradients and losses against a slow, obvious autograd reimplementation of the paper's Eq. 13
// (q_psi, omega, reward terms) and Eq. 14 (importance sampling) as reference_spec §5.2-5.6
// gives the authors' code, for every reward kind, IS mode, noise model, q_psi std
// parametrisation, antithetic setting and the paper-form options; the schedule (q_step switch,
// BC pre-training steps), where the entropy weight comes from, reward_rows,
// perturb_executed_actions; the ME-IRL limit (C -> 0, paper §3.5); the IS identities of
// Eq. 14; save/load as a unit and the schedule kept across a resume with another --steps; the
// gradient penalty's double backward through the custom tanh.
#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>
#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <cmath>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "algorithms/il/il_common.h"
#include "algorithms/il/meirl.h"
#include "algorithms/il/vild.h"
#include "algorithms/rl/sac.h"
#include "nets/mlp.h"
#include "nets/reward_net.h"
#include "tests/test_fixture.h"
#include "vild/error.h"
#include "vild/rl_trainer.h"
#include "vild/seeding.h"
#include "vild/task_pool.h"
#include "vild/time_account.h"
#include "vild/train_loop.h"

namespace vild::algo {
namespace {

using test::SeededTest;

// an RL trainer that only answers entropy_coef() (all VILD's update reads from it)
class FakeTrainer final : public RlTrainer {
 public:
  FakeTrainer(std::string name, double coef, TaskPool* pool = nullptr)
      : name_(std::move(name)), coef_(coef), pool_(pool) {}
  TaskPool* update_pool() override { return pool_; }
  std::string name() const override { return name_; }
  bool on_policy() const override { return name_ != "sac"; }
  int64_t batch_size() const override { return 1; }
  at::Tensor act(const at::Tensor&, bool) override { throw Error("FakeTrainer::act"); }
  Metrics update(ReplayBuffer&, RewardFunction&) override { return {}; }
  double entropy_coef() const override { return coef_; }
  at::Tensor log_prob(const at::Tensor& obs, const at::Tensor&) override {
    return at::zeros({obs.size(0)});
  }
  void seed_sampler(uint64_t) override {}
  void save(torch::serialize::OutputArchive&) const override {}
  void load(torch::serialize::InputArchive&) override {}

 private:
  std::string name_;
  double coef_;
  TaskPool* pool_;
};

constexpr int64_t kDs = 2, kDa = 2, kK = 3, kRowsPerK = 8, kB = 6;

// K demonstrators of kRowsPerK rows each (contiguous), actions in (-0.9, 0.9)
DemoTensors tiny_demos(uint64_t seed, double action_value = std::nan("")) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  DemoTensors d;
  const int64_t n = kK * kRowsPerK;
  d.states = at::randn({n, kDs}, gen);
  d.actions = std::isnan(action_value) ? 1.8 * at::rand({n, kDa}, gen) - 0.9
                                       : at::full({n, kDa}, action_value);
  d.ids = at::arange(kK, at::kLong).repeat_interleave(kRowsPerK);
  d.num_demonstrators = kK;
  for (int64_t k = 0; k < kK; ++k) {
    std::vector<int64_t> rows;
    for (int64_t i = 0; i < kRowsPerK; ++i) rows.push_back(k * kRowsPerK + i);
    d.demonstrator_rows.push_back(rows);
    d.true_cov.push_back(0.01 * static_cast<double>(k + 1));
    d.noise_models.push_back("normal");
  }
  return d;
}

TransitionBatch agent_batch(int64_t rows, uint64_t seed) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  TransitionBatch b;
  b.obs = at::randn({rows, kDs}, gen);
  b.act = 1.8 * at::rand({rows, kDa}, gen) - 0.9;
  return b;
}

IlCommonConfig tiny_common() {
  IlCommonConfig c;
  c.hidden = {4};
  c.activation = "tanh";
  c.lr = 0.01;
  c.batch_size = kB;
  c.seed = 3;
  return c;
}

VildConfig tiny_config() {
  VildConfig c;
  c.q_step = 2;
  c.q_step_until = 0.5;
  c.psi_lr = 0.02;
  c.bc_steps = 0;
  c.noise_t = 0.1;  // so that the trace term is visible
  return c;
}

std::unique_ptr<Vild> make_vild(const VildConfig& cfg, const IlCommonConfig& common,
                                const std::string& algo = "trpo", int64_t max_steps = 100,
                                DemoTensors demos = tiny_demos(1)) {
  at::manual_seed(42);  // the networks' init draws from the global generator
  auto v = std::make_unique<Vild>(std::move(demos), cfg, common, algo, "HalfCheetah-v2", max_steps);
  // make the covariances differ per demonstrator and per dim (so IS and d_a > 1 matter)
  c10::NoGradGuard g;
  v->noise()->omega().copy_(at::tensor({-1.0f, -2.0f, -0.5f, -1.5f, -0.3f, -2.5f}).view({kDa, kK}));
  return v;
}

// ---------------------------------------------------------------------------------------------
// The reference: the same networks (a second learner's, used as function evaluators only), stepped
// by torch's own Adam on losses written out from reference_spec §5.3-5.6 / Eq. 13-14.
struct Reference {
  Vild& twin;  // only reward_net(), noise(), posterior() are used
  VildConfig cfg;
  IlCommonConfig common;
  std::string reward;  // "linear", "softplus", "logsig-neg"
  at::Generator gen;
  torch::optim::Adam reward_adam, noise_adam, psi_adam;
  double psi_loss = 0, omega_loss = 0, reward_loss = 0, gp = 0;

  Reference(Vild& v, const VildConfig& c, const IlCommonConfig& cm, std::string r,
            const at::Generator& state_from)
      : twin(v),
        cfg(c),
        common(cm),
        reward(std::move(r)),
        gen(at::make_generator<at::CPUGeneratorImpl>()),
        reward_adam(v.reward_net()->parameters(), torch::optim::AdamOptions(cm.lr)),
        noise_adam(v.noise()->parameters(), torch::optim::AdamOptions(cm.lr)),
        psi_adam(v.posterior()->parameters(), torch::optim::AdamOptions(c.psi_lr)) {
    gen.set_state(state_from.get_state());
  }

  at::Tensor cov(const at::Tensor& k) {  // C_omega(k) = diag(exp(omega[:, k])) + 1e-8
    return at::exp(twin.noise()->omega().t()).index_select(0, k) + 1e-8;
  }
  // -log p_omega(u | a, k) per entry without constants; its log-normaliser
  at::Tensor nll(const at::Tensor& u, const at::Tensor& a, const at::Tensor& c) {
    if (cfg.noise == "laplace") return (u - a).abs() / at::sqrt(c / 2);
    return 0.5 * (u - a).pow(2) / c;
  }
  at::Tensor log_norm(const at::Tensor& c) {
    if (cfg.noise == "laplace") return at::log(at::sqrt(c / 2));
    return 0.5 * at::log(c);
  }
  // the RL reward r(s, a) of logits f
  at::Tensor r_of(const at::Tensor& f) {
    if (reward == "linear") return cfg.reward_clip * at::sigmoid(f);
    if (reward == "softplus") return at::softplus(f);
    return -at::softplus(f);  // log sigmoid(-f)
  }
  // q_psi samples: a~ and log q(a~) [R]
  std::pair<at::Tensor, at::Tensor> sample(const at::Tensor& s, const at::Tensor& u,
                                           const at::Tensor& k, bool antithetic,
                                           at::Tensor* mean = nullptr, at::Tensor* log_std = nullptr) {
    const nets::GaussianParams p = twin.posterior()->forward(s, u, k);
    const at::Tensor eps = at::randn(p.mean.sizes(), gen);
    const at::Tensor noise = at::exp(p.log_std) * eps;
    const at::Tensor raw = antithetic ? at::cat({p.mean + noise, p.mean - noise}) : p.mean + noise;
    const at::Tensor eps_r = antithetic ? at::cat({eps, eps}) : eps;
    const at::Tensor ls_r = antithetic ? at::cat({p.log_std, p.log_std}) : p.log_std;
    const at::Tensor gauss = (-0.5 * eps_r.pow(2) - ls_r - 0.5 * std::log(2 * M_PI)).sum(1);
    at::Tensor a = raw, lq = gauss;
    if (cfg.posterior != "gaussian") {
      a = at::tanh(raw);
      lq = gauss - at::log(1 - a.pow(2) + 1e-8).sum(1);
    }
    if (mean) *mean = p.mean;
    if (log_std) *log_std = p.log_std;
    return {a, lq};
  }
  void psi(const at::Tensor& idx, double ew) {
    const at::Tensor s = twin.demos().states.index_select(0, idx);
    const at::Tensor u = twin.demos().actions.index_select(0, idx);
    const at::Tensor k = twin.demos().ids.index_select(0, idx);
    const at::Tensor c = cov(k).detach();
    at::Tensor mean, log_std;
    auto [a, lq] = sample(s, u, k, cfg.antithetic, &mean, &log_std);
    const int64_t rep = a.size(0) / s.size(0);
    const at::Tensor s_r = s.repeat({rep, 1}), u_r = u.repeat({rep, 1}), c_r = c.repeat({rep, 1});
    const at::Tensor r = r_of(twin.reward_net()->logits(at::cat({s_r, a}, 1)));
    const at::Tensor e = nll(u_r, a, c_r).mean();
    const at::Tensor big_r = r.mean() - ew * lq.mean();
    at::Tensor loss = -(big_r / static_cast<double>(kDa) / cfg.psi_coef - e);
    if (cfg.min_cov_scale) loss = loss * c_r.min();
    loss = loss + cfg.psi_penalty * (mean.pow(2).mean() + log_std.pow(2).mean());
    std::vector<at::Tensor> params = twin.posterior()->parameters();
    const auto grads = torch::autograd::grad({loss}, params, {}, false, false, true);
    for (size_t i = 0; i < params.size(); ++i) params[i].mutable_grad() = grads[i];
    psi_adam.step();
    psi_loss = loss.item<double>();
  }
  void omega(const at::Tensor& idx) {
    const at::Tensor s = twin.demos().states.index_select(0, idx);
    const at::Tensor u = twin.demos().actions.index_select(0, idx);
    const at::Tensor k = twin.demos().ids.index_select(0, idx);
    at::Tensor a;
    {
      c10::NoGradGuard g;
      a = sample(s, u, k, false).first;
    }
    const at::Tensor c = cov(k);
    at::Tensor loss = nll(u, a, c).mean() + log_norm(c).mean();
    if (cfg.noise == "gaussian") loss = loss - 0.5 * cfg.noise_t * cfg.noise_t * c.reciprocal().mean();
    noise_adam.zero_grad();
    loss.backward();
    noise_adam.step();
    omega_loss = loss.item<double>();
  }
  // Eq. 14 as spec §5.5: k ~ p per row, a position uniform in k's remaining pool
  std::pair<at::Tensor, at::Tensor> is_rows(const at::Tensor& idx0) {
    if (cfg.is == "none") return {idx0, at::ones({idx0.size(0)})};
    at::Tensor score;
    {
      c10::NoGradGuard g;
      const at::Tensor c_all = cov(at::arange(kK, at::kLong)).to(at::kDouble);  // [K, d]
      score = cfg.is_distribution == "paper"
                  ? c_all.reciprocal().sum(1)
                  : at::exp(twin.noise()->omega().t().mean(1)).to(at::kDouble).reciprocal();
    }
    const at::Tensor p = score / score.sum();
    const at::Tensor ks = at::multinomial(p.to(at::kFloat).to(at::kDouble), kB, true, gen);
    const at::Tensor pos = at::rand({kB}, gen, at::TensorOptions().dtype(at::kDouble));
    std::vector<std::vector<int64_t>> pools = twin.demos().demonstrator_rows;
    std::vector<int64_t> rows;
    std::vector<float> w;
    for (int64_t j = 0; j < kB; ++j) {
      const int64_t k = ks[j].item<int64_t>();
      auto& pool = pools[static_cast<size_t>(k)];
      const auto n = static_cast<int64_t>(pool.size());
      const auto i = std::min(n - 1, static_cast<int64_t>(std::floor(pos[j].item<double>() * n)));
      rows.push_back(cfg.is_reference_draw ? i + pool.front() : pool[static_cast<size_t>(i)]);
      pool.erase(pool.begin() + i);
      const double full = 1.0 / (kK * p[k].item<double>());
      w.push_back(static_cast<float>(cfg.is == "full"        ? full
                                     : cfg.is == "truncated" ? std::min(1.0, full)
                                                             : 1.0));
    }
    return {at::tensor(rows, at::kLong), at::tensor(w)};
  }
  void reward_step(const at::Tensor& idx0, const TransitionBatch& agent) {
    auto [idx, w] = is_rows(idx0);
    const at::Tensor s = twin.demos().states.index_select(0, idx);
    const at::Tensor u = twin.demos().actions.index_select(0, idx);
    const at::Tensor k = twin.demos().ids.index_select(0, idx);
    at::Tensor a;
    {
      c10::NoGradGuard g;
      a = sample(s, u, k, false).first;
    }
    const at::Tensor xr = at::cat({s, a}, 1), xf = at::cat({agent.obs, agent.act}, 1);
    auto& net = twin.reward_net();
    const at::Tensor fr = net->logits(xr), ff = net->logits(xf);
    at::Tensor loss;
    if (reward == "linear") {
      loss = -((w * r_of(fr)).mean() - r_of(ff).mean());
    } else {
      // BCE(f, 1) = softplus(-f), BCE(f, 0) = softplus(f); bce_negative swaps the labels
      const double sign = reward == "softplus" ? 1.0 : -1.0;
      loss = (w * at::softplus(-sign * fr)).mean() + at::softplus(sign * ff).mean();
    }
    // spec §4.3 (equal sizes, so no subsampling): lambda mean((||grad D(x^)|| - 1)^2)
    const double lambda = common.gp_lambda >= 0 ? common.gp_lambda : 10.0;
    const at::Tensor alpha = at::rand({kB, 1}, gen);
    const at::Tensor xh = (alpha * xr + (1 - alpha) * xf).detach().requires_grad_(true);
    const at::Tensor d = reward == "linear" ? cfg.reward_clip * at::sigmoid(net->logits(xh))
                                            : net->logits(xh);
    const at::Tensor g = torch::autograd::grad({d.sum()}, {xh}, {}, true, true)[0];
    const at::Tensor pen = lambda * (g.norm(2, {1}) - 1).pow(2).mean();
    reward_adam.zero_grad();
    (loss + pen).backward();
    reward_adam.step();
    reward_loss = loss.item<double>();
    gp = pen.item<double>();
  }
  void update(const TransitionBatch& agent, double ew, int qs) {
    const int64_t n = twin.demos().rows();
    const at::Tensor idx0 = at::randperm(n, gen, at::TensorOptions().dtype(at::kLong)).narrow(0, 0, kB);
    psi(idx0, ew);
    omega(idx0);
    for (int i = 1; i < qs; ++i) {
      const at::Tensor idx = at::randperm(n, gen, at::TensorOptions().dtype(at::kLong)).narrow(0, 0, kB);
      psi(idx, ew);
      omega(idx);
    }
    reward_step(idx0, agent);
  }
};

double metric(const Metrics& m, const std::string& key) {
  for (const auto& [k, v] : m)
    if (k == key) return v;
  ADD_FAILURE() << "no metric " << key;
  return std::nan("");
}

// max |a - b| over the named parameters (and their gradients) of two modules
void expect_same_module(const torch::nn::Module& a, const torch::nn::Module& b, const char* what,
                        double tol) {
  const auto pa = a.named_parameters(), pb = b.named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& item : pa) {
    const at::Tensor& x = item.value();
    const at::Tensor& y = pb[item.key()];
    EXPECT_LE((x - y).abs().max().item<double>(), tol) << what << " param " << item.key();
    ASSERT_EQ(x.grad().defined(), y.grad().defined()) << what << " grad " << item.key();
    if (x.grad().defined()) {
      const double scale = 1.0 + y.grad().abs().max().item<double>();
      EXPECT_LE((x.grad() - y.grad()).abs().max().item<double>(), 1e-4 * scale)
          << what << " grad " << item.key();
    }
  }
}

// max |change| of a module's parameters relative to a snapshot
double max_change(const torch::nn::Module& m, const std::vector<at::Tensor>& before) {
  double c = 0;
  const auto ps = m.parameters();
  for (size_t i = 0; i < ps.size(); ++i) c = std::max(c, (ps[i] - before[i]).abs().max().item<double>());
  return c;
}
std::vector<at::Tensor> snapshot(const torch::nn::Module& m) {
  std::vector<at::Tensor> s;
  for (const auto& p : m.parameters()) s.push_back(p.detach().clone());
  return s;
}

struct Case {
  std::string reward;  // linear, softplus, logsig-neg
  std::string is;
  std::string noise;
  std::string psi_std;
  bool antithetic;
  std::string posterior;
  std::string is_distribution;
  bool reference_draw;
  int64_t total_step;  // before (q_step 2) or after (1) the switch at 50
};

std::string describe(const Case& c) {
  return c.reward + " is=" + c.is + " noise=" + c.noise + " std=" + c.psi_std +
         " antithetic=" + std::to_string(c.antithetic) + " posterior=" + c.posterior +
         " is_dist=" + c.is_distribution + " ref_draw=" + std::to_string(c.reference_draw) +
         " step=" + std::to_string(c.total_step);
}

// one Vild::update() against the reference: parameters, last gradients and losses
void check_update(const Case& c) {
  SCOPED_TRACE(describe(c));
  VildConfig cfg = tiny_config();
  cfg.reward = c.reward == "linear" ? "linear" : "logsigmoid";
  cfg.is = c.is;
  cfg.noise = c.noise;
  cfg.psi_std = c.psi_std;
  cfg.antithetic = c.antithetic;
  cfg.posterior = c.posterior;
  cfg.is_distribution = c.is_distribution;
  cfg.is_reference_draw = c.reference_draw;
  IlCommonConfig common = tiny_common();
  common.bce_negative = c.reward == "logsig-neg" ? 1 : 0;
  auto v = make_vild(cfg, common);
  auto twin = make_vild(cfg, common);
  expect_same_module(*v->posterior(), *twin->posterior(), "init", 0);
  Reference ref(*twin, cfg, common, c.reward, v->generator());
  FakeTrainer trainer("trpo", 0.3);
  const TransitionBatch agent = agent_batch(kB, 9);
  const auto before = snapshot(*v->reward_net());
  const Metrics m = v->update(agent, trainer, c.total_step);
  const int qs = c.total_step > 50 ? 1 : 2;
  ref.update(agent, 0.3, qs);
  EXPECT_EQ(metric(m, "vild/q_step"), qs);
  EXPECT_GT(max_change(*v->reward_net(), before), 1e-3);  // the update did move the reward
  expect_same_module(*v->posterior(), *twin->posterior(), "posterior", 2e-5);
  expect_same_module(*v->noise(), *twin->noise(), "noise", 2e-5);
  expect_same_module(*v->reward_net(), *twin->reward_net(), "reward", 2e-5);
  EXPECT_NEAR(metric(m, "vild/psi_loss"), ref.psi_loss, 1e-5 * (1 + std::abs(ref.psi_loss)));
  EXPECT_NEAR(metric(m, "vild/omega_loss"), ref.omega_loss, 1e-5 * (1 + std::abs(ref.omega_loss)));
  EXPECT_NEAR(metric(m, "vild/reward_loss"), ref.reward_loss, 1e-5 * (1 + std::abs(ref.reward_loss)));
  EXPECT_NEAR(metric(m, "vild/gp"), ref.gp, 1e-5 * (1 + std::abs(ref.gp)));
  EXPECT_EQ(metric(m, "vild/entropy_weight"), 0.3);
  // the learners' generators end in the same state: the same draws in the same order
  EXPECT_TRUE(v->generator().get_state().equal(ref.gen.get_state()));
}

// every reward kind x IS mode x noise model x std parametrisation x antithetic setting
void check_all(const std::string& reward) {
  for (const char* is : {"none", "truncated", "full", "sampling-only"})
    for (const char* noise : {"gaussian", "laplace"})
      for (const char* std_mode : {"free", "state"})
        for (bool anti : {true, false}) {
          check_update({reward, is, noise, std_mode, anti, "tanh", "geo-mean", true, 10});
          if (::testing::Test::HasFailure()) return;
        }
}

class VildUpdateTest : public SeededTest {};

TEST_F(VildUpdateTest, LinearRewardMatchesTheReference) { check_all("linear"); }
TEST_F(VildUpdateTest, LogSigmoidRewardMatchesTheReference) { check_all("softplus"); }
TEST_F(VildUpdateTest, LogSigmoidNegativeRewardMatchesTheReference) { check_all("logsig-neg"); }

// the reward step's loss and gradient penalty run beside each other on the trainer's update
// threads (penalised_step): bit for bit the same parameters as without threads, on both reward
// kinds, both activations and every gradient-penalty mode
TEST_F(VildUpdateTest, UpdateThreadsChangeNothing) {
  TaskPool one(1), two(2);
  for (const char* reward : {"linear", "logsigmoid"})
    for (auto act : {nets::Activation::kTanh, nets::Activation::kRelu})
      for (GpMode gp : {GpMode::kMix, GpMode::kReal, GpMode::kFake}) {
        SCOPED_TRACE(std::string(reward) + " " + nets::to_string(act) + " gp=" + to_string(gp));
        VildConfig cfg = tiny_config();
        cfg.reward = reward;
        IlCommonConfig common = tiny_common();
        common.activation = nets::to_string(act);
        common.gp_mode = gp;
        auto a = make_vild(cfg, common), b = make_vild(cfg, common), c = make_vild(cfg, common);
        FakeTrainer ta("sac", 0.3), tb("sac", 0.3, &one), tc("sac", 0.3, &two);
        for (int u = 0; u < 3; ++u) {
          const TransitionBatch agent = agent_batch(kB, 20 + u);
          const Metrics ma = a->update(agent, ta, 100), mb = b->update(agent, tb, 100),
                        mc = c->update(agent, tc, 100);
          for (const char* key : {"vild/reward_loss", "vild/gp"}) {
            EXPECT_EQ(metric(ma, key), metric(mb, key)) << key;
            EXPECT_EQ(metric(ma, key), metric(mc, key)) << key;
          }
          EXPECT_GT(metric(ma, "vild/gp"), 0);
        }
        expect_same_module(*a->reward_net(), *b->reward_net(), "one thread", 0);
        expect_same_module(*a->reward_net(), *c->reward_net(), "two threads", 0);
        expect_same_module(*a->posterior(), *c->posterior(), "posterior", 0);
      }
}

// SAC minibatches of the tiny dims: next states, rewards (unused: the learner relabels) and
// terminal flags too
TransitionBatch sac_batch(int64_t rows, uint64_t seed) {
  TransitionBatch b = agent_batch(rows, seed);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed + 1000);
  b.next_obs = at::randn({rows, kDs}, gen);
  b.reward = at::zeros({rows});
  b.terminated = (at::rand({rows}, gen) < 0.2).to(at::kFloat);
  b.truncated = at::zeros({rows});
  return b;
}

// the train loop's off-policy schedule (off_policy_reward_and_rl_update: SAC's steps beside
// VILD's next q_psi and omega steps) is the reference's order (VILD's update, then SAC's on
// the relabelled batch) bit for bit, on one and two update threads, across the q_step switch,
// and through a save/load of both while a first pair is prepared
TEST_F(VildUpdateTest, TheLoopsOffPolicyScheduleIsTheReferenceOrder) {
  for (const char* reward : {"linear", "logsigmoid"})
    for (int threads : {1, 2}) {
      SCOPED_TRACE(std::string(reward) + " threads " + std::to_string(threads));
      VildConfig cfg = tiny_config();  // q_step 2 until step 50, then 1
      cfg.reward = reward;
      const IlCommonConfig common = tiny_common();
      SacConfig sc;
      sc.hidden = {8, 8};
      sc.update_threads = threads;
      auto make_sac = [&] {
        at::manual_seed(5);
        return std::make_unique<Sac>(kDs, kDa, sc);
      };
      auto ref = make_vild(cfg, common, "sac"), loop = make_vild(cfg, common, "sac");
      auto ref_sac = make_sac(), loop_sac = make_sac();
      TimeAccount times;
      Metrics mr, ml;
      for (int u = 0; u < 8; ++u) {
        const TransitionBatch batch = sac_batch(kB, 50 + u);
        const int64_t step = 45 + 2 * u;
        mr = ref->update(batch, *ref_sac, step);
        const Metrics mr_sac = ref_sac->update_on(batch, ref->reward_function());
        mr.insert(mr.end(), mr_sac.begin(), mr_sac.end());
        ml = off_policy_reward_and_rl_update(*loop_sac, *loop, batch, 1, step, times);
        // the next env step's executed-action noise (VILD's Sigma_k), after the loop has made
        // the next first pair
        at::Tensor ar = at::zeros({1, kDa}), al = at::zeros({1, kDa});
        ref->perturb_executed_actions(ar);
        loop->perturb_executed_actions(al);
        EXPECT_TRUE(ar.equal(al)) << "update " << u;
        // what the progress rows log: the covariances as this update left them
        EXPECT_EQ(ref->cov_estimate(), loop->cov_estimate()) << "update " << u;
        for (const auto& [key, value] : mr)
          if (key.rfind("time/", 0) != 0) {
            EXPECT_EQ(metric(ml, key), value) << key << " update " << u;
          }
        if (u == 3) {
          // a checkpoint between two updates: VILD's prepared first pair goes with it
          torch::serialize::OutputArchive va, sa;
          loop->save(va);
          loop_sac->save(sa);
          std::stringstream vb, sb;
          va.save_to(vb);
          sa.save_to(sb);
          IlCommonConfig other = common;
          other.seed = 99;
          at::manual_seed(7);
          loop = std::make_unique<Vild>(tiny_demos(1), cfg, other, "sac", "HalfCheetah-v2", 100);
          loop_sac = make_sac();
          torch::serialize::InputArchive vi, si;
          vi.load_from(vb);
          si.load_from(sb);
          loop->load(vi);
          loop_sac->load(si);
          EXPECT_EQ(ref->cov_estimate(), loop->cov_estimate()) << "after the load";
        }
      }
      // the loop has made the next update's first pair already; the next update uses it
      const TransitionBatch last = sac_batch(kB, 99);
      const Metrics er = ref->update(last, *ref_sac, 61), el = loop->update(last, *loop_sac, 61);
      for (const auto& [key, value] : er)
        if (key.rfind("time/", 0) != 0) {
          EXPECT_EQ(metric(el, key), value) << key;
        }
      expect_same_module(*ref->posterior(), *loop->posterior(), "posterior", 0);
      expect_same_module(*ref->noise(), *loop->noise(), "noise", 0);
      expect_same_module(*ref->reward_net(), *loop->reward_net(), "reward", 0);
      expect_same_module(*ref_sac->policy(), *loop_sac->policy(), "policy", 0);
      expect_same_module(*ref_sac->critic(), *loop_sac->critic(), "critic", 0);
      EXPECT_EQ(ref_sac->entropy_coef(), loop_sac->entropy_coef());
      EXPECT_TRUE(ref->generator().get_state().equal(loop->generator().get_state()));
      EXPECT_GT(times.seconds("reward_update"), 0);
      EXPECT_GT(times.seconds("rl_update"), 0);
      EXPECT_GT(times.seconds("reward_update.q_psi"), 0);
    }
}

TEST_F(VildUpdateTest, PaperFormsAndDrawsMatchTheReference) {
  // the paper's IS distribution, the untanh'd Gaussian q_psi, the true draw without replacement,
  // and a step after the q_step switch
  for (const char* is : {"truncated", "full"})
    for (const char* posterior : {"tanh", "gaussian"})
      for (const char* dist : {"geo-mean", "paper"})
        for (bool ref_draw : {true, false}) {
          check_update({"linear", is, "gaussian", "free", true, posterior, dist, ref_draw, 10});
          if (HasFailure()) return;
        }
  check_update({"linear", "truncated", "gaussian", "free", true, "tanh", "geo-mean", true, 51});
  check_update({"softplus", "none", "laplace", "state", false, "gaussian", "paper", true, 51});
}

TEST_F(VildUpdateTest, QStepSwitchesAfterTheGivenFractionOfTheSteps) {
  VildConfig cfg;
  cfg.q_step_until = 0.25;
  Vild trpo(tiny_demos(1), cfg, tiny_common(), "trpo", "HalfCheetah-v2", 1000);
  EXPECT_EQ(trpo.q_step_at(0), 10);
  EXPECT_EQ(trpo.q_step_at(250), 10);  // total_step <= max_steps / 4: q_step
  EXPECT_EQ(trpo.q_step_at(251), 1);
  EXPECT_DOUBLE_EQ(trpo.q_step_switch(), 250);
  Vild sac(tiny_demos(1), cfg, tiny_common(), "sac", "HalfCheetah-v2", 1000);
  EXPECT_EQ(sac.q_step_at(0), 1);
  cfg.q_step = 4;
  Vild ppo(tiny_demos(1), cfg, tiny_common(), "ppo", "HalfCheetah-v2", 1000);
  EXPECT_EQ(ppo.q_step_at(250), 4);
  EXPECT_EQ(ppo.q_step_at(251), 1);
  // update() runs that many pairs: its generator advances by q_step draws of index + samples
  FakeTrainer t("ppo", 0.1);
  const TransitionBatch agent = agent_batch(kB, 2);
  EXPECT_EQ(metric(ppo.update(agent, t, 250), "vild/q_step"), 4);
  EXPECT_EQ(metric(ppo.update(agent, t, 251), "vild/q_step"), 1);
}

TEST_F(VildUpdateTest, EntropyWeightComesFromTheTrainerUnlessConfigured) {
  const TransitionBatch agent = agent_batch(kB, 2);
  VildConfig cfg = tiny_config();
  FakeTrainer t("trpo", 0.25);
  auto v = make_vild(cfg, tiny_common());
  EXPECT_EQ(metric(v->update(agent, t, 0), "vild/entropy_weight"), 0.25);
  cfg.entropy_weight = 1.0;  // the paper's Eq. 13
  auto w = make_vild(cfg, tiny_common());
  EXPECT_EQ(metric(w->update(agent, t, 0), "vild/entropy_weight"), 1.0);
  // and it is the weight the q_psi loss uses: the reference with 1.0 gives the same posterior
  auto x = make_vild(cfg, tiny_common());
  auto twin = make_vild(cfg, tiny_common());
  Reference ref(*twin, cfg, tiny_common(), "linear", x->generator());
  x->update(agent, t, 0);
  ref.update(agent, 1.0, 2);
  expect_same_module(*x->posterior(), *twin->posterior(), "posterior", 2e-5);
}

TEST_F(VildUpdateTest, BcPretrainingRunsCeilStepsOverTheDemosInFileOrder) {
  // spec §5.7: epochs = ceil(bc_steps / (N / B)), ceil(N / B) batches each: N = 24, B = 6,
  // bc_steps 10 -> 3 epochs x 4 = 12 steps; 1/2 mean((mu - u)^2), fresh Adam(psi_lr)
  VildConfig cfg = tiny_config();
  cfg.bc_steps = 10;
  IlCommonConfig common = tiny_common();
  common.batch_size = 5;  // N = 24, B = 5: ceil(10 / 4.8) = 3 epochs x 5 batches (last of 4 rows)
  auto v = make_vild(cfg, common);
  auto twin = make_vild(cfg, common);
  const auto log_std = v->posterior()->named_parameters()["log_std"].detach().clone();
  const Metrics m = v->pretrain();
  EXPECT_EQ(metric(m, "vild/bc_steps"), 15);
  torch::optim::Adam adam(twin->posterior()->parameters(), torch::optim::AdamOptions(cfg.psi_lr));
  const DemoTensors& d = twin->demos();
  double last = 0;
  for (int e = 0; e < 3; ++e)
    for (int64_t start = 0; start < 24; start += 5) {
      const int64_t len = std::min<int64_t>(5, 24 - start);
      const at::Tensor s = d.states.narrow(0, start, len), u = d.actions.narrow(0, start, len);
      const at::Tensor mu = twin->posterior()->forward(s, u, d.ids.narrow(0, start, len)).mean;
      const at::Tensor loss = 0.5 * (mu - u).pow(2).mean();
      adam.zero_grad();
      loss.backward();
      adam.step();
      last = loss.item<double>();
    }
  EXPECT_NEAR(metric(m, "vild/bc_loss"), last, 1e-6);
  expect_same_module(*v->posterior(), *twin->posterior(), "bc", 2e-5);
  // the std is not trained; a second call does nothing
  EXPECT_TRUE(v->posterior()->named_parameters()["log_std"].equal(log_std));
  EXPECT_TRUE(v->pretrain().empty());
  cfg.bc_steps = 0;
  EXPECT_TRUE(make_vild(cfg, common)->pretrain().empty());
}

TEST_F(VildUpdateTest, RewardRowsFollowTheIsMode) {
  const at::Tensor idx0 = at::arange(kB, at::kLong);
  for (const char* is : {"none", "truncated", "full", "sampling-only"}) {
    SCOPED_TRACE(is);
    VildConfig cfg = tiny_config();
    cfg.is = is;
    auto v = make_vild(cfg, tiny_common());
    {
      // demonstrator 1 is 1000x more precise than the others
      c10::NoGradGuard g;
      v->noise()->omega().copy_(at::tensor({0.f, -6.9078f, 0.f, 0.f, -6.9078f, 0.f}).view({kDa, kK}));
    }
    auto [rows, w] = v->reward_rows(idx0);
    if (std::string(is) == "none") {
      EXPECT_TRUE(rows.equal(idx0));  // the q-step's uniform minibatch, unweighted
      EXPECT_FALSE(w.defined());
      continue;
    }
    // p(1) = 1000 / 1002: (nearly) every row from demonstrator 1's rows [8, 16)
    int64_t from1 = 0;
    for (int64_t j = 0; j < kB; ++j) from1 += rows[j].item<int64_t>() >= 8 && rows[j].item<int64_t>() < 16;
    EXPECT_GE(from1, kB - 1);
    if (std::string(is) == "sampling-only") {
      EXPECT_FALSE(w.defined());
      continue;
    }
    ASSERT_TRUE(w.defined());
    const double w1 = 1.0 / (3 * 1000.0 / 1002.0);  // 1 / (K p(1))
    for (int64_t j = 0; j < kB; ++j) {
      const int64_t r = rows[j].item<int64_t>();
      const double expect = r >= 8 && r < 16 ? w1 : (std::string(is) == "full" ? 1002.0 / 3 : 1.0);
      EXPECT_NEAR(w[j].item<double>(), expect, 1e-3 * expect) << "row " << r;
    }
  }
}

TEST_F(VildUpdateTest, PerturbExecutedActionsAddsNoiseTTimesAStandardNormal) {
  VildConfig cfg = tiny_config();
  cfg.noise_t = 0.1;
  auto v = make_vild(cfg, tiny_common());
  // its own stream, seeded from the learner's seed: the learner's generator is not touched
  at::Generator g =
      at::make_generator<at::CPUGeneratorImpl>(derive_seed(tiny_common().seed, "vild_perturb"));
  const at::Tensor learner_state = v->generator().get_state();
  at::Tensor a = at::full({4, kDa}, 0.5f);
  v->perturb_executed_actions(a);
  const at::Tensor expect = 0.5 + 0.1 * at::randn({4, kDa}, g);
  EXPECT_LE((a - expect).abs().max().item<double>(), 1e-6);
  EXPECT_TRUE(v->generator().get_state().equal(learner_state));
  EXPECT_GT((a - 0.5).abs().max().item<double>(), 1e-3);
  cfg.noise_t = 0;
  auto z = make_vild(cfg, tiny_common());
  at::Tensor b = at::full({4, kDa}, 0.5f);
  const at::Tensor state = z->generator().get_state();
  z->perturb_executed_actions(b);
  EXPECT_TRUE(b.equal(at::full({4, kDa}, 0.5f)));
  EXPECT_TRUE(z->generator().get_state().equal(state));  // no draw
}

TEST_F(VildUpdateTest, AllCovariancesAtZeroGiveMeIrlsRewardStep) {
  // paper §3.5: with C_k -> 0 the posterior is q(a | s, u, k) = delta(a - u) and IS weights are 1,
  // so VILD's reward step is ME-IRL's. Every demo action is u* = tanh(tanh(0.3)) and the posterior
  // is made to put all its mass there (zero mean heads with bias 0.3, log-std at its -20 floor)
  const double u_star = std::tanh(std::tanh(0.3));
  VildConfig cfg = tiny_config();
  cfg.is = "none";
  cfg.q_step = 1;
  cfg.psi_lr = 1e-12;  // the q-step must not move the collapsed posterior
  cfg.antithetic = false;
  IlCommonConfig common = tiny_common();
  common.batch_size = kK * kRowsPerK;  // the whole demo set: the minibatch order is irrelevant
  common.gp_mode = GpMode::kFake;      // a deterministic penalty point
  auto v = make_vild(cfg, common, "trpo", 100, tiny_demos(1, u_star));
  {
    c10::NoGradGuard g;
    v->noise()->omega().fill_(-40.0);  // C = e^-40 + 1e-8
    for (auto& item : v->posterior()->named_parameters()) {
      if (item.key() == "mean_heads.weight") item.value().zero_();
      if (item.key() == "mean_heads.bias") item.value().fill_(0.3);
      if (item.key() == "log_std") item.value().fill_(-20.0);
    }
  }
  MeIrl meirl(tiny_demos(1, u_star), MeIrlConfig{}, common, "trpo", "HalfCheetah-v2");
  {
    c10::NoGradGuard g;
    auto pv = v->reward_net()->parameters(), pm = meirl.reward_net()->parameters();
    ASSERT_EQ(pv.size(), pm.size());
    for (size_t i = 0; i < pv.size(); ++i) pm[i].copy_(pv[i]);
  }
  FakeTrainer t("trpo", 1e-4);
  const TransitionBatch agent = agent_batch(kK * kRowsPerK, 4);
  const Metrics mv = v->update(agent, t, 0);
  const Metrics mm = meirl.update(agent, t, 0);
  const auto pv = v->reward_net()->parameters(), pm = meirl.reward_net()->parameters();
  for (size_t i = 0; i < pv.size(); ++i) {
    EXPECT_LE((pv[i] - pm[i]).abs().max().item<double>(), 1e-6) << "param " << i;
    EXPECT_LE((pv[i].grad() - pm[i].grad()).abs().max().item<double>(), 1e-5) << "grad " << i;
  }
  double meirl_loss_value = std::nan("");
  for (const auto& [k, x] : mm)
    if (k.find("loss") != std::string::npos && k.find("gp") == std::string::npos) meirl_loss_value = x;
  EXPECT_NEAR(metric(mv, "vild/reward_loss"), meirl_loss_value, 1e-5);
}

TEST_F(VildUpdateTest, ImportanceWeightsSatisfyEq14) {
  // E_{k ~ p}[w(k) f(k)] = E_{k ~ nu}[f(k)] = mean_k f(k) for the full weights nu(k) / p(k);
  // truncated weights are <= 1 and never more than the full ones; sampling-only weights are 1
  const at::Tensor geo = at::tensor({0.02f, 0.1f, 0.5f, 1.3f});
  const at::Tensor f = at::tensor({3.0, -1.0, 0.5, 2.0}, at::kDouble);
  const auto full = vild_is_distribution(geo, VildIs::kFull);
  const at::Tensor p = full.probs.to(at::kDouble), w = full.weights.to(at::kDouble);
  EXPECT_NEAR(p.sum().item<double>(), 1.0, 1e-6);
  EXPECT_NEAR((p * w * f).sum().item<double>(), f.mean().item<double>(), 1e-5);
  EXPECT_NEAR((p * w).sum().item<double>(), 1.0, 1e-6);
  // p(k) proportional to 1 / geo(k)
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(p[k].item<double>() * geo[k].item<double>(), p[0].item<double>() * 0.02, 1e-6);
  const auto tr = vild_is_distribution(geo, VildIs::kTruncated);
  EXPECT_TRUE((tr.weights <= 1.0f).all().item<bool>());
  EXPECT_TRUE(tr.weights.equal(at::clamp_max(full.weights, 1.0f)));
  EXPECT_TRUE(vild_is_distribution(geo, VildIs::kSamplingOnly).weights.equal(at::ones({4})));
  // Monte Carlo through the draw: the weighted mean of f over drawn rows estimates mean_k f(k)
  std::vector<std::vector<int64_t>> pools(4);
  for (int64_t i = 0; i < 400; ++i) pools[static_cast<size_t>(i / 100)].push_back(i);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(5);
  double acc = 0;
  const int reps = 400;
  for (int r = 0; r < reps; ++r) {
    at::Tensor ks;
    vild_is_draw(pools, full.probs, 64, false, gen, &ks);
    acc += (full.weights.index_select(0, ks).to(at::kDouble) * f.index_select(0, ks)).mean().item<double>();
  }
  EXPECT_NEAR(acc / reps, f.mean().item<double>(), 0.05);
  // the paper's form: p(k) proportional to ||vec C_k^-1||_1; for d_a = 1 the same as geo-mean
  const at::Tensor c = at::tensor({0.1, 0.4, 0.2, 0.2}, at::kDouble).view({2, 2});  // [K, d]
  const auto paper = vild_is_distribution_from_score(c.reciprocal().sum(1), VildIs::kFull);
  EXPECT_NEAR(paper.probs[0].item<double>(), 12.5 / (12.5 + 10.0), 1e-6);
  const auto geo2 = vild_is_distribution(at::sqrt(c.prod(1)).to(at::kFloat), VildIs::kFull);
  EXPECT_GT(std::abs(geo2.probs[0].item<double>() - paper.probs[0].item<double>()), 0.01);
  const at::Tensor c1 = at::tensor({0.1, 0.4}, at::kDouble);
  EXPECT_TRUE(at::allclose(vild_is_distribution_from_score(c1.reciprocal(), VildIs::kFull).probs,
                           vild_is_distribution(c1.to(at::kFloat), VildIs::kFull).probs));
}

TEST_F(VildUpdateTest, GradientPenaltyDoubleBackwardThroughTheCustomTanh) {
  // the reward net's tanh is nets::fast_tanh, an autograd::Function; the penalty differentiates
  // its backward. Second derivative of tanh: -2 y (1 - y^2)
  const at::Tensor x = at::linspace(-3, 3, 41).requires_grad_(true);
  const at::Tensor y = nets::fast_tanh(x);
  const at::Tensor g = torch::autograd::grad({y.sum()}, {x}, {}, true, true)[0];
  const at::Tensor gg = torch::autograd::grad({g.sum()}, {x})[0];
  const at::Tensor t = at::tanh(x.detach());
  EXPECT_LE((g.detach() - (1 - t * t)).abs().max().item<double>(), 1e-6);
  EXPECT_LE((gg - (-2 * t * (1 - t * t))).abs().max().item<double>(), 1e-5);
  // the penalty's parameter gradient equals the one through torch's own tanh
  nets::RewardNet net(kDs, kDa, std::vector<int64_t>{6, 5}, nets::Activation::kTanh, 5.0);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
  const at::Tensor xr = at::randn({7, kDs + kDa}, gen), xf = at::randn({7, kDs + kDa}, gen);
  auto grads = [&](bool exact) {
    std::unique_ptr<nets::ExactTorchOpsGuard> guard;
    if (exact) guard = std::make_unique<nets::ExactTorchOpsGuard>();
    at::Generator g2 = at::make_generator<at::CPUGeneratorImpl>(2);
    const at::Tensor gp = gradient_penalty([&](const at::Tensor& z) { return net->forward(z); }, xr,
                                           xf, GpMode::kMix, 10.0, 1.0, g2);
    return torch::autograd::grad({gp}, net->parameters());
  };
  const auto fast = grads(false), exact = grads(true);
  double worst = 0, largest = 0;
  for (size_t i = 0; i < fast.size(); ++i) {
    worst = std::max(worst, (fast[i] - exact[i]).abs().max().item<double>());
    largest = std::max(largest, exact[i].abs().max().item<double>());
  }
  EXPECT_GT(largest, 1e-2);
  EXPECT_LE(worst, 1e-5 * largest);
  // and a central finite difference in double of the penalty (through torch's tanh, the oracle)
  nets::RewardNet dnet(kDs, kDa, std::vector<int64_t>{6, 5}, nets::Activation::kTanh, 5.0);
  dnet->to(at::kDouble);
  const at::Tensor xd = at::randn({5, kDs + kDa}, gen).to(at::kDouble);
  auto pen = [&]() {
    at::Generator g3 = at::make_generator<at::CPUGeneratorImpl>(3);
    return gradient_penalty([&](const at::Tensor& z) { return dnet->forward(z); }, xd, xd + 0.5,
                            GpMode::kMix, 10.0, 1.0, g3);
  };
  at::Tensor w0 = dnet->parameters()[0];
  const at::Tensor analytic = torch::autograd::grad({pen()}, {w0})[0];
  auto set = [&](int64_t j, double value) {
    c10::NoGradGuard ng;
    w0.view({-1})[j].fill_(value);
  };
  for (int64_t j = 0; j < 4; ++j) {
    const double h = 1e-6;
    const double orig = w0.view({-1})[j].item<double>();
    set(j, orig + h);
    const double up = pen().item<double>();
    set(j, orig - h);
    const double down = pen().item<double>();
    set(j, orig);
    EXPECT_NEAR(analytic.view({-1})[j].item<double>(), (up - down) / (2 * h), 1e-5) << j;
  }
}

TEST_F(VildUpdateTest, SaveLoadRestoresEverythingAnUpdateUses) {
  VildConfig cfg = tiny_config();
  cfg.bc_steps = 3;
  FakeTrainer t("trpo", 0.3);
  const TransitionBatch agent = agent_batch(kB, 6);
  auto a = make_vild(cfg, tiny_common());
  a->pretrain();
  a->update(agent, t, 1);
  a->update(agent, t, 2);
  torch::serialize::OutputArchive out;
  a->save(out);
  std::stringstream buf;
  out.save_to(buf);
  IlCommonConfig other = tiny_common();
  other.seed = 99;  // a different generator and init: all must come from the archive
  at::manual_seed(7);
  Vild b(tiny_demos(1), cfg, other, "trpo", "HalfCheetah-v2", 100);
  torch::serialize::InputArchive in;
  in.load_from(buf);
  b.load(in);
  EXPECT_TRUE(b.pretrain().empty());  // pre-training is not repeated after a resume
  const Metrics ma = a->update(agent, t, 3), mb = b.update(agent, t, 3);
  ASSERT_EQ(ma.size(), mb.size());
  for (size_t i = 0; i < ma.size(); ++i) {
    EXPECT_EQ(ma[i].first, mb[i].first);
    if (ma[i].first.rfind("time/", 0) == 0) continue;  // the parts' wall times
    EXPECT_EQ(ma[i].second, mb[i].second) << ma[i].first;
  }
  const std::vector<std::pair<torch::nn::Module*, torch::nn::Module*>> modules = {
      {a->posterior().get(), b.posterior().get()},
      {a->noise().get(), b.noise().get()},
      {a->reward_net().get(), b.reward_net().get()}};
  for (const auto& [ma_, mb_] : modules) {
    const auto pa = ma_->parameters(), pb = mb_->parameters();
    for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(pa[i].equal(pb[i])) << i;
  }
  EXPECT_EQ(a->cov_estimate(), b.cov_estimate());
}

TEST_F(VildUpdateTest, ResumeWithAnotherStepCountKeepsTheQStepSchedule) {
  VildConfig cfg = tiny_config();
  cfg.q_step = -1;  // 10 on-policy
  cfg.q_step_until = 0.25;
  auto a = make_vild(cfg, tiny_common(), "trpo", 1000);  // switch after step 250
  torch::serialize::OutputArchive out;
  a->save(out);
  std::stringstream buf;
  out.save_to(buf);
  cfg.q_step = 3;  // resumed with other flags: --steps 4000 and --vild.q-step 3
  auto b = make_vild(cfg, tiny_common(), "trpo", 4000);
  EXPECT_EQ(b->q_step_at(251), 3);
  torch::serialize::InputArchive in;
  in.load_from(buf);
  b->load(in);
  EXPECT_DOUBLE_EQ(b->q_step_switch(), 250);
  EXPECT_EQ(b->q_step_at(250), 10);
  EXPECT_EQ(b->q_step_at(251), 1);
  const std::string js = b->summary_json();
  EXPECT_TRUE(js.find("\"q_step_switch\":250,") != std::string::npos ||
              js.find("\"q_step_switch\":250.0") != std::string::npos)
      << js;
}

TEST_F(VildUpdateTest, PaperFormOptionsAreChecked) {
  VildConfig cfg = tiny_config();
  cfg.is_distribution = "l1";
  EXPECT_THROW(make_vild(cfg, tiny_common()), Error);
  cfg = tiny_config();
  cfg.posterior = "beta";
  EXPECT_THROW(make_vild(cfg, tiny_common()), Error);
  // the untanh'd posterior's samples leave [-1, 1] when its std is large (the squashed ones never)
  cfg = tiny_config();
  cfg.posterior = "gaussian";
  auto v = make_vild(cfg, tiny_common());
  const DemoTensors& d = v->demos();
  const auto q = v->sample_posterior(d.states, d.actions, d.ids, true);
  EXPECT_GT(q.action.abs().max().item<double>(), 1.0);
  EXPECT_TRUE(at::allclose(q.action, q.raw));
  cfg.posterior = "tanh";
  auto w = make_vild(cfg, tiny_common());
  EXPECT_LT(w->sample_posterior(d.states, d.actions, d.ids, true).action.abs().max().item<double>(), 1.0);
}

}  // namespace
}  // namespace vild::algo
