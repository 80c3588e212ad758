#include "core/sim/world.h"

#include <box2d/box2d.h>

#include <cmath>
#include <mutex>
#include <numbers>

namespace verbd::sim {

Result<Scene> make_scene(const Scenario& scenario) {
  if (Status st = validate_scenario(scenario); !st) return st.error();
  const auto actor = controlled_agent(scenario);
  if (!actor) return Error{"the scenario has no agent to control", "objects"};
  Scene scene;
  scene.actor = *actor;
  scene.verb = scenario.verb;
  const auto place_binding = bind_roles(scenario, "go");
  if (place_binding) scene.place = scenario.find(place_binding->back().second);
  const bool leads = scenario.verb == "follow" || scenario.verb == "meet";
  for (std::size_t i = 0; i < scenario.objects.size(); ++i) {
    const ObjectSpec& o = scenario.objects[i];
    scene.objects.push_back({o.name, o.cls, o.radius});
    scene.start.push_back(o.start);
    ControllerKind kind = ControllerKind::kNone;
    if (i == scene.actor) {
      kind = ControllerKind::kActor;
    } else if (o.cls == ObjectClass::kAgent && scene.place) {
      kind = leads ? ControllerKind::kLeader : ControllerKind::kEnemy;
    }
    scene.controllers.push_back(kind);
  }
  return scene;
}

WorldSnapshot initial_snapshot(const Scene& scene) {
  WorldSnapshot s;
  for (const ObjectState& o : scene.start) {
    s.bodies.push_back({static_cast<float>(o.x), static_cast<float>(o.y), static_cast<float>(o.heading),
                        static_cast<float>(o.vx), static_cast<float>(o.vy), static_cast<float>(o.omega)});
  }
  s.scripts.assign(scene.start.size(), ScriptState{});
  return s;
}

std::vector<ObjectState> object_states(const WorldSnapshot& snapshot) {
  std::vector<ObjectState> out;
  out.reserve(snapshot.bodies.size());
  for (const BodyState& b : snapshot.bodies) out.push_back({b.x, b.y, b.angle, b.vx, b.vy, b.omega});
  return out;
}

void init_physics() {
  static std::once_flag once;
  std::call_once(once, [] {
    // (The process-wide settings that make rebuilding worlds cheap — malloc
    // keeping freed memory, a coarse gettimeofday for Box2D's profile — are
    // the executable's choice: server/process_tuning.h.)
    // b2Contact::InitializeRegisters runs on the first contact creation;
    // two overlapping circles force it.
    b2World world(b2Vec2(0, 0));
    b2CircleShape circle;
    circle.m_radius = 0.25f;
    for (int i = 0; i < 2; ++i) {
      b2BodyDef def;
      def.type = b2_dynamicBody;
      def.position.Set(0.1f * static_cast<float>(i), 0);
      world.CreateBody(&def)->CreateFixture(&circle, 1.0f);
    }
    world.Step(Physics::kTimeStep, 1, 1);
    world.Step(Physics::kTimeStep, 1, 1);
  });
}

World::World(const Scene& scene, const WorldSnapshot& snapshot)
    : scene_(scene),
      world_(std::make_unique<b2World>(b2Vec2(0, 0))),
      scripts_(snapshot.scripts),
      actions_done_(snapshot.actions_done) {
  init_physics();
  world_->SetAllowSleeping(false);
  // Creation order is fixed: the walls, then the objects in scene order.
  {
    b2BodyDef def;  // static
    b2Body* walls = world_->CreateBody(&def);
    const float s = static_cast<float>(kRoomSize);
    const b2Vec2 corners[4] = {b2Vec2(0, 0), b2Vec2(s, 0), b2Vec2(s, s), b2Vec2(0, s)};
    for (int i = 0; i < 4; ++i) {
      b2EdgeShape edge;
      edge.SetTwoSided(corners[i], corners[(i + 1) % 4]);
      b2FixtureDef fd;
      fd.shape = &edge;
      fd.friction = Physics::kAgentFriction;
      walls->CreateFixture(&fd);
    }
  }
  bodies_.reserve(scene.objects.size());
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const TrackObject& o = scene.objects[i];
    const BodyState& b = snapshot.bodies[i];
    b2BodyDef def;
    def.position.Set(b.x, b.y);
    def.angle = b.angle;
    def.allowSleep = false;
    b2CircleShape circle;
    circle.m_radius = static_cast<float>(o.radius);
    b2FixtureDef fd;
    fd.shape = &circle;
    if (o.cls == ObjectClass::kAgent) {
      def.type = b2_dynamicBody;
      def.linearVelocity.Set(b.vx, b.vy);
      def.angularVelocity = b.omega;
      def.linearDamping = Physics::kAgentDamping;
      def.angularDamping = Physics::kAgentDamping;
      fd.density = Physics::kAgentDensity;
      fd.friction = Physics::kAgentFriction;
      fd.restitution = 0;
    } else {
      def.type = b2_staticBody;
      fd.isSensor = true;
    }
    b2Body* body = world_->CreateBody(&def);
    body->CreateFixture(&fd);
    bodies_.push_back(body);
  }
}

World::~World() = default;

WorldSnapshot World::snapshot() const {
  WorldSnapshot s;
  s.bodies.reserve(bodies_.size());
  for (const b2Body* body : bodies_) {
    const b2Vec2 p = body->GetPosition(), v = body->GetLinearVelocity();
    s.bodies.push_back({p.x, p.y, body->GetAngle(), v.x, v.y, body->GetAngularVelocity()});
  }
  s.scripts = scripts_;
  s.actions_done = actions_done_;
  return s;
}

ObjectState predict_free_motion(const ObjectState& s, double radius, Action a) {
  const double dt = Physics::kTimeStep, c = Physics::kAgentDamping;
  const double alpha = Physics::kTorquePerMass / (0.5 * radius * radius);  // torque / inertia of a disc
  const int turn = a.right() ? 1 : a.left() ? -1 : 0;
  const int thrust = a.forward() ? 1 : a.back() ? -1 : 0;
  ObjectState k = s;
  for (int step = 0; step < Physics::kStepsPerAction; ++step) {
    if (turn == 0) k.omega *= Physics::kAngularDecay;
    const double push = dt * Physics::kThrustPerMass * thrust;
    k.vx = (k.vx + push * std::cos(k.heading)) / (1.0 + dt * c);
    k.vy = (k.vy + push * std::sin(k.heading)) / (1.0 + dt * c);
    k.omega = (k.omega + dt * alpha * turn) / (1.0 + dt * c);
    k.heading += dt * k.omega;
    k.x += dt * k.vx;
    k.y += dt * k.vy;
  }
  return k;
}

double predict_free_heading(const ObjectState& s, double radius, Action a) {
  // predict_free_motion's heading and spin updates alone, in its order.
  const double dt = Physics::kTimeStep, c = Physics::kAgentDamping;
  const double alpha = Physics::kTorquePerMass / (0.5 * radius * radius);
  const int turn = a.right() ? 1 : a.left() ? -1 : 0;
  double heading = s.heading, omega = s.omega;
  for (int step = 0; step < Physics::kStepsPerAction; ++step) {
    if (turn == 0) omega *= Physics::kAngularDecay;
    omega = (omega + dt * alpha * turn) / (1.0 + dt * c);
    heading += dt * omega;
  }
  return heading;
}

Action World::scripted_action(std::size_t i) const {
  const b2Body* body = bodies_[i];
  const b2Vec2 v = body->GetLinearVelocity();
  const float angle = body->GetAngle();
  Action a;
  const ScriptState& st = scripts_[i];
  const bool stopped = st.arrived || (scene_.controllers[i] == ControllerKind::kEnemy && st.intercepted);
  if (stopped) {
    // Brakes: turns its heading onto the line of its motion and pushes
    // against the motion. Below 0.35 m/s a push (0.7 m/s per action) would
    // overshoot, so damping finishes the stop.
    const double speed = std::hypot(v.x, v.y);
    if (speed <= 0.35) return a;
    const double motion = std::atan2(v.y, v.x);
    const double ahead = normalize_angle(motion - angle), astern = normalize_angle(motion + std::numbers::pi - angle);
    const bool use_back = std::fabs(ahead) <= std::fabs(astern);  // moving forwards: brake with B
    const double error = use_back ? ahead : astern;
    if (error > 0.3) a.bits |= Action::kRight;
    if (error < -0.3) a.bits |= Action::kLeft;
    if (std::fabs(error) < 0.5) a.bits |= use_back ? Action::kBack : Action::kForward;
    return a;
  }
  const b2Vec2 target = bodies_[*scene_.place]->GetPosition();
  const b2Vec2 p = body->GetPosition();
  const double bearing = normalize_angle(std::atan2(target.y - p.y, target.x - p.x) - angle);
  // Turns only when the turn, predicted over the action, brings the heading
  // closer to the place than not turning (turning on every action would
  // build up spin and overshoot).
  const ObjectState me{p.x, p.y, angle, v.x, v.y, body->GetAngularVelocity()};
  const double radius = scene_.objects[i].radius;
  double best = std::fabs(normalize_angle(bearing - (predict_free_heading(me, radius, Action{}) - angle)));
  for (const std::uint8_t turn : {Action::kLeft, Action::kRight}) {
    const double after = predict_free_heading(me, radius, Action{turn}) - angle;
    const double residual = std::fabs(normalize_angle(bearing - after));
    if (residual < best - 0.05) {
      best = residual;
      a.bits = turn;
    }
  }
  if (actions_done_ % Physics::kEnemyThrustPeriod == 0 && std::fabs(bearing) < std::numbers::pi / 2) {
    a.bits |= Action::kForward;
  }
  return a;
}

ActionOutcome World::act(Action actor_action) {
  const std::size_t n = bodies_.size();
  ActionOutcome out;
  out.actions.assign(n, Action{});
  out.collided.assign(n * n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    switch (scene_.controllers[i]) {
      case ControllerKind::kActor: out.actions[i] = actor_action; break;
      case ControllerKind::kEnemy:
      case ControllerKind::kLeader: out.actions[i] = scripted_action(i); break;
      case ControllerKind::kNone: break;
    }
  }
  for (int step = 0; step < Physics::kStepsPerAction; ++step) {
    for (std::size_t i = 0; i < n; ++i) {
      if (scene_.objects[i].cls != ObjectClass::kAgent) continue;
      b2Body* body = bodies_[i];
      const Action a = out.actions[i];
      const float mass = body->GetMass(), angle = body->GetAngle();
      const b2Vec2 heading(std::cos(angle), std::sin(angle));
      if (a.forward()) body->ApplyForceToCenter(Physics::kThrustPerMass * mass * heading, true);
      if (a.back()) body->ApplyForceToCenter(-Physics::kThrustPerMass * mass * heading, true);
      if (a.left()) body->ApplyTorque(-Physics::kTorquePerMass * mass, true);
      if (a.right()) body->ApplyTorque(Physics::kTorquePerMass * mass, true);
      if (!a.left() && !a.right()) body->SetAngularVelocity(body->GetAngularVelocity() * Physics::kAngularDecay);
    }
    world_->Step(Physics::kTimeStep, Physics::kVelocityIterations, Physics::kPositionIterations);
    // Contacts and sensor overlaps of this substep, by the extractor's own
    // circle test, so that simulated and uploaded tracks agree.
    for (std::size_t a = 0; a < n; ++a) {
      const b2Vec2 pa = bodies_[a]->GetPosition();
      for (std::size_t b = a + 1; b < n; ++b) {
        const b2Vec2 pb = bodies_[b]->GetPosition();
        if (circles_touch({pa.x, pa.y, 0, 0, 0, 0}, scene_.objects[a].radius, {pb.x, pb.y, 0, 0, 0, 0},
                          scene_.objects[b].radius)) {
          out.collided[a * n + b] = out.collided[b * n + a] = 1;
        }
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (scene_.controllers[i] != ControllerKind::kEnemy && scene_.controllers[i] != ControllerKind::kLeader) continue;
    if (out.collided[i * n + scene_.actor]) scripts_[i].intercepted = true;
    // Arrival: the agent's centre is inside the place (the first touch of its
    // rim would leave a stopped leader blocking the place's edge).
    const b2Vec2 d = bodies_[i]->GetPosition() - bodies_[*scene_.place]->GetPosition();
    const double r = scene_.objects[*scene_.place].radius;
    if (d.LengthSquared() < r * r) scripts_[i].arrived = true;
    // A leader pushed off the place (no longer touching it) heads back;
    // an enemy's stop is for good.
    if (scene_.controllers[i] == ControllerKind::kLeader && scripts_[i].arrived) {
      const double reach = r + scene_.objects[i].radius + kContactSlop;
      if (d.LengthSquared() >= reach * reach) scripts_[i].arrived = false;
    }
  }
  ++actions_done_;
  return out;
}

Transition advance(const Scene& scene, const WorldSnapshot& from, Action actor_action) {
  World world(scene, from);
  Transition t;
  t.outcome = world.act(actor_action);
  t.next = world.snapshot();
  return t;
}

}  // namespace verbd::sim
