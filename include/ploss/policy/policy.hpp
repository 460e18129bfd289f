#pragma once
// Policies pi(belief, depth) -> action behind one contract (docs/METHOD.md, "Models"): open-loop action
// sequences (the paper's experiments) and closed-loop policies that look at the belief.
//
// Depth convention: the belief at depth l (root = 0) takes action pi(b_l, l), which leads to the
// beliefs at depth l + 1; a policy for horizon L is asked for depths 0..L-1.
// Invariants: an open-loop policy has at least one action, all finite and of one dimension; a
// closed-loop policy's function is thread-safe (the trees call it from several threads).
#include <functional>
#include <string>
#include <vector>

#include "ploss/belief/particle_belief.hpp"
#include "ploss/core/types.hpp"

namespace ploss {

class Policy {
 public:
  using Fn = std::function<Vector(const ParticleBelief& belief, int depth)>;

  // a_l = actions[l]. Throws Error on an empty list, mixed dimensions or non-finite entries.
  static Policy open_loop(std::vector<Vector> actions, std::string name = "open-loop");
  // a_l = fn(b_l, l); horizon = how many depths it is defined for (0: any).
  static Policy closed_loop(Fn fn, int action_dim, std::string name = "closed-loop", int horizon = 0);

  // The action at `depth`. Throws Error past an open-loop sequence's end or on an action of the
  // wrong dimension or non-finite from a closed-loop function.
  Vector action(const ParticleBelief& belief, int depth) const;

  bool is_open_loop() const { return !fn_; }
  const std::vector<Vector>& actions() const { return actions_; }  // empty when closed-loop
  int action_dim() const { return dim_; }
  // Open-loop: the sequence's length; closed-loop: the horizon given (0: any).
  int horizon() const { return horizon_; }
  const std::string& name() const { return name_; }

 private:
  std::vector<Vector> actions_;
  Fn fn_;
  int dim_ = 0;
  int horizon_ = 0;
  std::string name_;
};

}  // namespace ploss
