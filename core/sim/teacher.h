// The scripted teacher: one steering policy per verb that produces
// successful demonstrations from generated scenarios (200 of 200 per verb
// for seeds 1 and 2) and from all 80 original layouts. It sees the true
// object states, like the original teacher.
//
//  go         drive to the place and stop in it
//  go_via     drive through the waypoint, then to the place and stop
//  follow     trail the leader at ~1.2 m without entering the place; once the
//             leader has reached it, take a free spot in the place and stop
//  intercept  chase the enemy's predicted position until touching it
//  avoid      drive to the free side of the place, detouring around the enemy
//  meet       take a free spot in the place beside the other agent and stop
//
// Steering: a velocity field gives the wanted velocity (towards the
// target; when stopping, slowing in proportion to the distance); a search
// over two actions (81 sequences) on the contact-free model
// (predict_free_motion) picks the action whose outcome is closest to it,
// prefers facing the target, and keeps clear of moving hazards (the enemy
// on its way to the place; the other agent while it comes in). The policy
// ends the episode once the verb is accomplished (and, for verbs that end
// at the place, the agent rests there).
//
// A TeacherPolicy is a value bound to one scene's object indices; it keeps
// no state between calls (it reads what it needs from the trajectory), and
// operator() is const, so one instance may serve many episodes of that
// scene, on any number of threads.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "core/qual/proposition.h"
#include "core/qual/result.h"
#include "core/sim/trajectory.h"

namespace verbd::sim {

// Longest teacher episode, in actions (18 s).
inline constexpr std::size_t kTeacherMaxActions = 120;

class TeacherPolicy {
 public:
  // Errors for an unknown verb, or a binding naming objects the scene lacks.
  static Result<TeacherPolicy> make(const Scene& scene, const std::string& verb, const RoleBinding& binding);

  // The next action, or nullopt once the verb is accomplished.
  std::optional<Action> operator()(const Scene& scene, const Trajectory& so_far) const;

 private:
  TeacherPolicy() = default;
  std::string verb_;
  std::size_t agent_ = 0, place_ = 0;
  std::optional<std::size_t> other_, waypoint_;
};

// Runs the teacher from the scene's start. The extractor must be built for
// scene.objects.
Result<Trajectory> demonstrate(const Scene& scene, const std::string& verb, const RoleBinding& binding,
                               const RelationExtractor& extractor, std::size_t max_actions = kTeacherMaxActions);

}  // namespace verbd::sim
