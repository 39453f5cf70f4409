#include "envs/box2d/bipedal_walker.h"

#include <box2d/box2d.h>

#include <cmath>
#include <stdexcept>

#include "envs/box2d/box2d_common.h"

namespace vild::envs {

namespace {

using box2d::kFps;
using box2d::vec;

constexpr const char* kId = "BipedalWalker-v2";
constexpr double kScale = BipedalWalker::kScale;
constexpr double kHullPoly[5][2] = {{-30, 9}, {6, 9}, {34, 1}, {34, -8}, {-30, -8}};
constexpr double kLegDown = -8.0 / kScale;
constexpr double kLegW = 8.0 / kScale, kLegH = 34.0 / kScale;

EnvSpec bipedal_walker_spec() {
  EnvSpec s;
  s.id = kId;
  s.obs_dim = 24;
  s.act_dim = 4;
  s.act_low = {-1.f, -1.f, -1.f, -1.f};
  s.act_high = {1.f, 1.f, 1.f, 1.f};
  s.max_episode_steps = 1600;
  s.dt = 1.0 / kFps;
  s.frame_skip = 1;
  s.backend = "box2d";
  s.reward_threshold = 300.0;
  return s;
}

// gym v2's LidarCallback: skip non-ground fixtures, keep the first reported ground hit and stop
class LidarCallback : public b2RayCastCallback {
 public:
  float fraction = 1.f;
  float ReportFixture(b2Fixture* fixture, const b2Vec2&, const b2Vec2&, float frac) override {
    if ((fixture->GetFilterData().categoryBits & 1) == 0) return 1.f;
    fraction = frac;
    return 0.f;
  }
};

b2Body* make_box_body(b2World& world, double x, double y, double angle, double hx, double hy) {
  b2BodyDef bd;
  bd.type = b2_dynamicBody;
  bd.position = vec(x, y);
  bd.angle = static_cast<float>(angle);
  b2Body* body = world.CreateBody(&bd);
  b2PolygonShape box;
  box.SetAsBox(static_cast<float>(hx), static_cast<float>(hy));
  b2FixtureDef fd;
  fd.shape = &box;
  fd.density = 1.f;
  fd.restitution = 0.f;
  fd.filter.categoryBits = 0x0020;
  fd.filter.maskBits = 0x0001;
  body->CreateFixture(&fd);
  return body;
}

b2RevoluteJoint* make_joint(b2World& world, b2Body* a, b2Body* b, b2Vec2 anchor_a, b2Vec2 anchor_b,
                            float speed, float lower, float upper) {
  b2RevoluteJointDef rjd;
  rjd.bodyA = a;
  rjd.bodyB = b;
  rjd.localAnchorA = anchor_a;
  rjd.localAnchorB = anchor_b;
  // pybox2d sets referenceAngle = bodyB.angle - bodyA.angle; Box2D C++ defaults to 0
  rjd.referenceAngle = b->GetAngle() - a->GetAngle();
  rjd.enableMotor = true;
  rjd.enableLimit = true;
  rjd.maxMotorTorque = static_cast<float>(BipedalWalker::kMotorsTorque);
  rjd.motorSpeed = speed;
  rjd.lowerAngle = lower;
  rjd.upperAngle = upper;
  return static_cast<b2RevoluteJoint*>(world.CreateJoint(&rjd));
}

}  // namespace

// gym's ContactDetector: hull contact ends the episode; lower legs keep boolean contact flags
class BipedalWalker::ContactListener : public b2ContactListener {
 public:
  explicit ContactListener(BipedalWalker& env) : env_(env) {}
  void BeginContact(b2Contact* contact) override {
    const b2Body* a = contact->GetFixtureA()->GetBody();
    const b2Body* b = contact->GetFixtureB()->GetBody();
    if (env_.hull_ == a || env_.hull_ == b) env_.game_over_ = true;
    for (int i : {1, 3})
      if (env_.legs_[i] == a || env_.legs_[i] == b) env_.leg_contact_[i] = true;
  }
  void EndContact(b2Contact* contact) override {
    const b2Body* a = contact->GetFixtureA()->GetBody();
    const b2Body* b = contact->GetFixtureB()->GetBody();
    for (int i : {1, 3})
      if (env_.legs_[i] == a || env_.legs_[i] == b) env_.leg_contact_[i] = false;
  }

 private:
  BipedalWalker& env_;
};

BipedalWalker::BipedalWalker()
    : Env(bipedal_walker_spec()), listener_(std::make_unique<ContactListener>(*this)) {
  terrain_x_.reserve(kTerrainLength);
  terrain_y_.reserve(kTerrainLength);
}

BipedalWalker::~BipedalWalker() = default;

std::array<double, 2> BipedalWalker::hull_position() const {
  if (!hull_) throw std::logic_error(std::string(kId) + ": hull_position() before reset()");
  const b2Vec2& p = hull_->GetPosition();
  return {static_cast<double>(p.x), static_cast<double>(p.y)};
}

void BipedalWalker::generate_terrain(NumpyRandom& rng) {
  // the GRASS state only (env_spec 11.2)
  double velocity = 0.0;
  double y = kTerrainHeight;
  int counter = kTerrainStartpad;
  bool oneshot = false;
  terrain_x_.clear();
  terrain_y_.clear();
  for (int i = 0; i < kTerrainLength; ++i) {
    terrain_x_.push_back(i * kTerrainStep);
    if (!oneshot) {
      velocity = 0.8 * velocity + 0.01 * box2d::sign(kTerrainHeight - y);
      if (i > kTerrainStartpad) velocity += rng.uniform(-1.0, 1.0) / kScale;
      y += velocity;
    }
    oneshot = false;
    terrain_y_.push_back(y);
    counter -= 1;
    if (counter == 0) {
      counter = static_cast<int>(rng.randint(kTerrainGrass / 2, kTerrainGrass));
      oneshot = true;
    }
  }
  // one static body per segment, in gym's creation order
  for (int i = 0; i < kTerrainLength - 1; ++i) {
    b2BodyDef bd;
    b2Body* t = world_->CreateBody(&bd);
    b2EdgeShape edge;
    edge.SetTwoSided(vec(terrain_x_[i], terrain_y_[i]), vec(terrain_x_[i + 1], terrain_y_[i + 1]));
    b2FixtureDef fd;
    fd.shape = &edge;
    fd.friction = static_cast<float>(kFriction);
    fd.filter.categoryBits = 0x0001;
    t->CreateFixture(&fd);
  }
}

void BipedalWalker::reset_impl(NumpyRandom& rng, double* obs) {
  // a fresh world: the old one is destroyed without EndContact callbacks
  world_ = std::make_unique<b2World>(b2Vec2(0.f, -10.f));
  world_->SetContactListener(listener_.get());
  hull_ = nullptr;
  legs_ = {};
  joints_ = {};
  leg_contact_ = {};
  game_over_ = false;
  prev_shaping_.reset();

  generate_terrain(rng);
  // gym's clouds are render-only but consume 10 x (1 + 5 x 2) uniform draws
  for (int i = 0; i < kTerrainLength / 20; ++i) {
    static_cast<void>(rng.uniform(0.0, kTerrainLength));
    for (int k = 0; k < 10; ++k) static_cast<void>(rng.uniform(0.0, 5 * kTerrainStep));
  }

  const double init_x = kTerrainStep * kTerrainStartpad / 2;
  const double init_y = kTerrainHeight + 2 * kLegH;
  {
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.position = vec(init_x, init_y);
    hull_ = world_->CreateBody(&bd);
    b2Vec2 verts[5];
    for (int k = 0; k < 5; ++k) verts[k] = vec(kHullPoly[k][0] / kScale, kHullPoly[k][1] / kScale);
    b2PolygonShape poly;
    poly.Set(verts, 5);
    b2FixtureDef fd;
    fd.shape = &poly;
    fd.density = 5.f;
    fd.friction = 0.1f;
    fd.restitution = 0.f;
    fd.filter.categoryBits = 0x0020;
    fd.filter.maskBits = 0x0001;
    hull_->CreateFixture(&fd);
    hull_->ApplyForceToCenter(vec(rng.uniform(-kInitialRandom, kInitialRandom), 0.0), true);
  }

  for (int n = 0; n < 2; ++n) {
    const int i = n == 0 ? -1 : 1;
    b2Body* upper = make_box_body(*world_, init_x, init_y - kLegH / 2 - kLegDown, i * 0.05,
                                  kLegW / 2, kLegH / 2);
    legs_[2 * n] = upper;
    joints_[2 * n] = make_joint(*world_, hull_, upper, vec(0.0, kLegDown), vec(0.0, kLegH / 2),
                                static_cast<float>(i), -0.8f, 1.1f);
    b2Body* lower = make_box_body(*world_, init_x, init_y - kLegH * 3 / 2 - kLegDown, i * 0.05,
                                  0.8 * kLegW / 2, kLegH / 2);
    legs_[2 * n + 1] = lower;
    joints_[2 * n + 1] = make_joint(*world_, upper, lower, vec(0.0, -kLegH / 2),
                                    vec(0.0, kLegH / 2), 1.f, -1.6f, -0.1f);
  }

  // gym returns the observation of an internal step([0, 0, 0, 0])
  const double zeros[4] = {0.0, 0.0, 0.0, 0.0};
  advance(zeros, obs);
}

StepResult BipedalWalker::step_impl(const float* action, double* obs) {
  if (!world_)
    throw std::logic_error(std::string(kId) + ": step() called before reset() (call reset first)");
  double a[4];
  for (int j = 0; j < 4; ++j) a[j] = box2d::clip_action(kId, action, j);
  return advance(a, obs);
}

StepResult BipedalWalker::advance(const double* action, double* obs) {
  // motors: speed from the sign, torque from the magnitude (env_spec 11.5)
  for (int j = 0; j < 4; ++j) {
    const double speed = (j % 2 == 0) ? kSpeedHip : kSpeedKnee;
    box2d::RevoluteMotor::set(
        joints_[j], static_cast<float>(speed * box2d::sign(action[j])),
        static_cast<float>(kMotorsTorque * std::clamp(std::abs(action[j]), 0.0, 1.0)));
  }

  world_->Step(static_cast<float>(1.0 / kFps), box2d::kVelocityIterations,
               box2d::kPositionIterations);

  const b2Vec2 pos = hull_->GetPosition();
  const b2Vec2 vel = hull_->GetLinearVelocity();

  // lidar (env_spec 11.6)
  double lidar[kLidarCount];
  for (int i = 0; i < kLidarCount; ++i) {
    LidarCallback cb;
    const double ang = 1.5 * i / 10.0;
    const b2Vec2 p2 = vec(pos.x + std::sin(ang) * kLidarRange, pos.y - std::cos(ang) * kLidarRange);
    world_->RayCast(&cb, pos, p2);
    lidar[i] = cb.fraction;
  }

  // observation (env_spec 11.7)
  obs[0] = hull_->GetAngle();
  obs[1] = 2.0 * hull_->GetAngularVelocity() / kFps;
  obs[2] = 0.3 * vel.x * (kViewportW / kScale) / kFps;
  obs[3] = 0.3 * vel.y * (kViewportH / kScale) / kFps;
  for (int n = 0; n < 2; ++n) {
    const b2RevoluteJoint* hip = joints_[2 * n];
    const b2RevoluteJoint* knee = joints_[2 * n + 1];
    double* o = obs + 4 + 5 * n;
    o[0] = hip->GetJointAngle();
    o[1] = hip->GetJointSpeed() / kSpeedHip;
    o[2] = knee->GetJointAngle() + 1.0;
    o[3] = knee->GetJointSpeed() / kSpeedKnee;
    o[4] = leg_contact_[2 * n + 1] ? 1.0 : 0.0;
  }
  for (int i = 0; i < kLidarCount; ++i) obs[14 + i] = lidar[i];

  // reward and termination (env_spec 11.8)
  StepResult r;
  double shaping = 130 * pos.x / kScale;
  shaping -= 5.0 * std::abs(obs[0]);
  if (prev_shaping_) r.reward = shaping - *prev_shaping_;
  prev_shaping_ = shaping;
  for (int j = 0; j < 4; ++j)
    r.reward -= 0.00035 * kMotorsTorque * std::clamp(std::abs(action[j]), 0.0, 1.0);

  if (game_over_ || pos.x < 0) {
    r.reward = -100;
    r.terminated = true;
  }
  if (pos.x > (kTerrainLength - kTerrainGrass) * kTerrainStep) r.terminated = true;
  return r;
}

std::unique_ptr<Env> make_bipedal_walker(const EnvOptions&) {
  return std::make_unique<BipedalWalker>();
}

}  // namespace vild::envs
