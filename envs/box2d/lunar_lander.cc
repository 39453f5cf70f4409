#include "envs/box2d/lunar_lander.h"

#include <box2d/box2d.h>

#include <cmath>
#include <stdexcept>

#include "envs/box2d/box2d_common.h"

namespace vild::envs {

namespace {

using box2d::kFps;
using box2d::vec;

constexpr const char* kId = "LunarLanderContinuous-v2";
constexpr double kScale = LunarLander::kScale;
constexpr double kW = LunarLander::kViewportW / kScale;  // 20 m
constexpr double kH = LunarLander::kViewportH / kScale;  // 13.333 m
// lengths in pixels (divided by kScale where used, as gym does)
constexpr double kLegAway = 20.0, kLegDown = 18.0, kLegW = 2.0, kLegH = 8.0;
constexpr double kLegSpringTorque = 40.0;
constexpr double kSideEngineHeight = 14.0, kSideEngineAway = 12.0;
constexpr double kLanderPoly[6][2] = {{-14, 17}, {-17, 0}, {-17, -10},
                                      {17, -10}, {17, 0},  {14, 17}};

EnvSpec lunar_lander_spec() {
  EnvSpec s;
  s.id = kId;
  s.obs_dim = 8;
  s.act_dim = 2;
  s.act_low = {-1.f, -1.f};
  s.act_high = {1.f, 1.f};
  s.max_episode_steps = 1000;
  s.dt = 1.0 / kFps;
  s.frame_skip = 1;
  s.backend = "box2d";
  s.reward_threshold = 200.0;
  return s;
}

}  // namespace

// gym's ContactDetector: booleans, not counters (env_spec 10.4)
class LunarLander::ContactListener : public b2ContactListener {
 public:
  explicit ContactListener(LunarLander& env) : env_(env) {}
  void BeginContact(b2Contact* contact) override {
    const b2Body* a = contact->GetFixtureA()->GetBody();
    const b2Body* b = contact->GetFixtureB()->GetBody();
    if (env_.lander_ == a || env_.lander_ == b) env_.game_over_ = true;
    for (int i = 0; i < 2; ++i)
      if (env_.legs_[i] == a || env_.legs_[i] == b) env_.leg_contact_[i] = true;
  }
  void EndContact(b2Contact* contact) override {
    const b2Body* a = contact->GetFixtureA()->GetBody();
    const b2Body* b = contact->GetFixtureB()->GetBody();
    for (int i = 0; i < 2; ++i)
      if (env_.legs_[i] == a || env_.legs_[i] == b) env_.leg_contact_[i] = false;
  }

 private:
  LunarLander& env_;
};

LunarLander::LunarLander()
    : Env(lunar_lander_spec()), listener_(std::make_unique<ContactListener>(*this)) {}

LunarLander::~LunarLander() = default;

bool LunarLander::lander_awake() const {
  if (!lander_) throw std::logic_error(std::string(kId) + ": lander_awake() before reset()");
  return lander_->IsAwake();
}

std::array<double, 2> LunarLander::lander_position() const {
  if (!lander_) throw std::logic_error(std::string(kId) + ": lander_position() before reset()");
  const b2Vec2& p = lander_->GetPosition();
  return {static_cast<double>(p.x), static_cast<double>(p.y)};
}

void LunarLander::reset_impl(NumpyRandom& rng, double* obs) {
  // a fresh world: the old one is destroyed without EndContact callbacks
  world_ = std::make_unique<b2World>(b2Vec2(0.f, -10.f));
  world_->SetContactListener(listener_.get());
  lander_ = nullptr;
  legs_ = {nullptr, nullptr};
  leg_contact_ = {false, false};
  game_over_ = false;
  prev_shaping_.reset();

  // terrain: 12 uniform heights, the helipad chunks flattened, smoothed with 0.33 (not 1/3)
  double height[kChunks + 1];
  for (double& h : height) h = rng.uniform(0.0, kH / 2);
  double chunk_x[kChunks];
  for (int i = 0; i < kChunks; ++i) chunk_x[i] = kW / (kChunks - 1) * i;
  helipad_y_ = kH / 4;
  for (int i = kChunks / 2 - 2; i <= kChunks / 2 + 2; ++i) height[i] = helipad_y_;
  double smooth_y[kChunks];
  for (int i = 0; i < kChunks; ++i) {
    const double prev = height[i == 0 ? kChunks : i - 1];  // Python's height[-1] is height[11]
    smooth_y[i] = 0.33 * (prev + height[i] + height[i + 1]);
  }

  // the moon: a bottom edge with default material, then the ten terrain edges (friction 0.1)
  b2BodyDef moon_def;
  b2Body* moon = world_->CreateBody(&moon_def);
  {
    b2EdgeShape edge;
    edge.SetTwoSided(vec(0.0, 0.0), vec(kW, 0.0));
    b2FixtureDef fd;
    fd.shape = &edge;
    moon->CreateFixture(&fd);
  }
  for (int i = 0; i < kChunks - 1; ++i) {
    b2EdgeShape edge;
    edge.SetTwoSided(vec(chunk_x[i], smooth_y[i]), vec(chunk_x[i + 1], smooth_y[i + 1]));
    b2FixtureDef fd;
    fd.shape = &edge;
    fd.density = 0.f;
    fd.friction = 0.1f;
    moon->CreateFixture(&fd);
  }

  // the lander, with a random initial force (x drawn first) that acts during the first step
  const double initial_y = kViewportH / kScale;
  {
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.position = vec(kViewportW / kScale / 2, initial_y);
    bd.angle = 0.f;
    lander_ = world_->CreateBody(&bd);
    b2Vec2 verts[6];
    for (int k = 0; k < 6; ++k)
      verts[k] = vec(kLanderPoly[k][0] / kScale, kLanderPoly[k][1] / kScale);
    b2PolygonShape poly;
    poly.Set(verts, 6);
    b2FixtureDef fd;
    fd.shape = &poly;
    fd.density = 5.f;
    fd.friction = 0.1f;
    fd.restitution = 0.f;
    fd.filter.categoryBits = 0x0010;
    fd.filter.maskBits = 0x0001;
    lander_->CreateFixture(&fd);
    const double fx = rng.uniform(-kInitialRandom, kInitialRandom);
    const double fy = rng.uniform(-kInitialRandom, kInitialRandom);
    lander_->ApplyForceToCenter(vec(fx, fy), true);
  }

  // legs i = -1 (legs[0], at +x) then +1, each on a spring-like motorised revolute joint
  for (int n = 0; n < 2; ++n) {
    const int i = n == 0 ? -1 : 1;
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.position = vec(kViewportW / kScale / 2 - i * kLegAway / kScale, initial_y);
    bd.angle = static_cast<float>(i * 0.05);
    b2Body* leg = world_->CreateBody(&bd);
    b2PolygonShape box;
    box.SetAsBox(static_cast<float>(kLegW / kScale), static_cast<float>(kLegH / kScale));
    b2FixtureDef fd;
    fd.shape = &box;
    fd.density = 1.f;
    fd.restitution = 0.f;
    fd.filter.categoryBits = 0x0020;
    fd.filter.maskBits = 0x0001;
    leg->CreateFixture(&fd);
    legs_[n] = leg;

    b2RevoluteJointDef rjd;
    rjd.bodyA = lander_;
    rjd.bodyB = leg;
    rjd.localAnchorA = vec(0.0, 0.0);
    rjd.localAnchorB = vec(i * kLegAway / kScale, kLegDown / kScale);
    // pybox2d sets referenceAngle = bodyB.angle - bodyA.angle; Box2D C++ defaults to 0
    rjd.referenceAngle = leg->GetAngle() - lander_->GetAngle();
    rjd.enableMotor = true;
    rjd.enableLimit = true;
    rjd.maxMotorTorque = static_cast<float>(kLegSpringTorque);
    rjd.motorSpeed = static_cast<float>(0.3 * i);
    if (i == -1) {
      rjd.lowerAngle = static_cast<float>(0.9 - 0.5);
      rjd.upperAngle = 0.9f;
    } else {
      rjd.lowerAngle = -0.9f;
      rjd.upperAngle = static_cast<float>(-0.9 + 0.5);
    }
    world_->CreateJoint(&rjd);
  }

  // gym returns the observation of an internal step([0, 0]) (2 dispersion draws, sets prev_shaping)
  advance(rng, 0.0, 0.0, obs);
}

StepResult LunarLander::step_impl(const float* action, double* obs) {
  if (!world_)
    throw std::logic_error(std::string(kId) + ": step() called before reset() (call reset first)");
  const double a0 = box2d::clip_action(kId, action, 0);
  const double a1 = box2d::clip_action(kId, action, 1);
  return advance(rng(), a0, a1, obs);
}

StepResult LunarLander::advance(NumpyRandom& rng, double a0, double a1, double* obs) {
  // engines (env_spec 10.5); the dispersion is drawn every step, d0 first
  const double angle = lander_->GetAngle();
  const double tip[2] = {std::sin(angle), std::cos(angle)};
  const double side[2] = {-tip[1], tip[0]};
  const double d0 = rng.uniform(-1.0, 1.0) / kScale;
  const double d1 = rng.uniform(-1.0, 1.0) / kScale;

  double m_power = 0.0;
  if (a0 > 0.0) {
    m_power = (std::clamp(a0, 0.0, 1.0) + 1.0) * 0.5;  // 0.5..1
    const double ox = tip[0] * (4 / kScale + 2 * d0) + side[0] * d1;
    const double oy = -tip[1] * (4 / kScale + 2 * d0) - side[1] * d1;
    const b2Vec2 pos = lander_->GetPosition();
    const b2Vec2 impulse_pos = vec(pos.x + ox, pos.y + oy);
    lander_->ApplyLinearImpulse(
        vec(-ox * kMainEnginePower * m_power, -oy * kMainEnginePower * m_power), impulse_pos, true);
  }

  double s_power = 0.0;
  if (std::abs(a1) > 0.5) {
    const double direction = box2d::sign(a1);
    s_power = std::clamp(std::abs(a1), 0.5, 1.0);
    const double ox = tip[0] * d0 + side[0] * (3 * d1 + direction * kSideEngineAway / kScale);
    const double oy = -tip[1] * d0 - side[1] * (3 * d1 + direction * kSideEngineAway / kScale);
    const b2Vec2 pos = lander_->GetPosition();
    // 17 in x and SIDE_ENGINE_HEIGHT = 14 in y: the asymmetry is gym's
    const b2Vec2 impulse_pos =
        vec(pos.x + ox - tip[0] * 17 / kScale, pos.y + oy + tip[1] * kSideEngineHeight / kScale);
    lander_->ApplyLinearImpulse(
        vec(-ox * kSideEnginePower * s_power, -oy * kSideEnginePower * s_power), impulse_pos, true);
  }

  world_->Step(static_cast<float>(1.0 / kFps), box2d::kVelocityIterations,
               box2d::kPositionIterations);

  // observation (env_spec 10.6; s1 divided by W/2 = 10 as in 0.10.5)
  const b2Vec2 pos = lander_->GetPosition();
  const b2Vec2 vel = lander_->GetLinearVelocity();
  const double half_w = kViewportW / kScale / 2;
  const double half_h = kViewportH / kScale / 2;
  obs[0] = (pos.x - half_w) / half_w;
  obs[1] = (pos.y - (helipad_y_ + kLegDown / kScale)) / half_w;
  obs[2] = vel.x * half_w / kFps;
  obs[3] = vel.y * half_h / kFps;
  obs[4] = lander_->GetAngle();
  obs[5] = 20.0 * lander_->GetAngularVelocity() / kFps;
  obs[6] = leg_contact_[0] ? 1.0 : 0.0;
  obs[7] = leg_contact_[1] ? 1.0 : 0.0;

  // reward (env_spec 10.7)
  StepResult r;
  const double shaping = -100 * std::sqrt(obs[0] * obs[0] + obs[1] * obs[1]) -
                         100 * std::sqrt(obs[2] * obs[2] + obs[3] * obs[3]) -
                         100 * std::abs(obs[4]) + 10 * obs[6] + 10 * obs[7];
  if (prev_shaping_) r.reward = shaping - *prev_shaping_;
  prev_shaping_ = shaping;
  r.reward -= m_power * 0.30;
  r.reward -= s_power * 0.03;

  if (game_over_ || std::abs(obs[0]) >= 1.0) {
    r.terminated = true;
    r.reward = -100;
  }
  // checked second: at rest wins over a crash in the same step
  if (!lander_->IsAwake()) {
    r.terminated = true;
    r.reward = +100;
  }
  return r;
}

std::unique_ptr<Env> make_lunar_lander_continuous(const EnvOptions&) {
  return std::make_unique<LunarLander>();
}

}  // namespace vild::envs
