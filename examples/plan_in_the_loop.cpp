// Planning in the loop: the user's own loop around the library's Planner and particle filter.
//
// What you provide: a robot or simulator (here a few lines below: the true state, moved by the
// motion model and observed by the beacon sensor), the candidates and the decision's parameters.
// What the library provides: at each step the choice among the candidates from the current
// belief with the guarantee of decide() (Planner::plan), and the belief update (the bootstrap
// particle filter). Open-loop candidates are read receding-horizon (shift: at step t, actions
// t .. t + L - 1).
//
//   ploss_example_plan_in_the_loop [N] [histories] [steps]   (defaults: 150, 30, 4)
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "ploss/ploss.hpp"

using namespace ploss;

namespace {

Vector vec2(double x, double y) {
  Vector v(2);
  v << x, y;
  return v;
}

int arg(int argc, char** argv, int i, int def) { return argc > i ? std::atoi(argv[i]) : def; }

}  // namespace

int main(int argc, char** argv) {
  try {
    const int n = arg(argc, argv, 1, 150), histories = arg(argc, argv, 2, 30), steps = arg(argc, argv, 3, 4);
    if (steps < 1) throw Error("steps: must be >= 1");
    const Scenario s = beacon_scenario1();  // the problem: motion, beacon sensor, prior, reward -H

    // The candidates: two open-loop routes and a closed-loop policy towards (6.5, 6.5).
    std::vector<Vector> right_then_up(6, vec2(1, 0)), up_then_right(6, vec2(0, 1));
    for (int k = 0; k < 6; ++k) {
      right_then_up.push_back(vec2(0, 1));
      up_then_right.push_back(vec2(1, 0));
    }
    const auto goal_seeking = [](const ParticleBelief& b, int) {
      const Vector d = vec2(6.5, 6.5) - b.mean();
      return d.norm() > 1.0 ? Vector(d / d.norm()) : d;
    };
    const std::vector<Policy> candidates = {Policy::open_loop(right_then_up, "right-then-up"),
                                            Policy::open_loop(up_then_right, "up-then-right"),
                                            Policy::closed_loop(goal_seeking, 2, "goal-seeking")};

    // The decision's parameters: every one passed explicitly (defaults in decision.hpp).
    DecisionParams params;
    params.seed = 1;
    params.particles = n;
    params.tree = s.params.tree;
    params.tree.horizon = 4;
    params.tree.root_observations = histories;
    params.levels = {25, 50};
    params.repetitions = 4;
    params.delta = 2.0;
    params.risk = 0.2;
    PlannerParams planner_params;
    planner_params.open_loop = OpenLoopMode::kShift;
    const Planner planner(s.problem, candidates, params, planner_params);

    // The simulator: its own streams (Purpose::kUser), apart from the library's.
    rng::Stream sim(params.seed, rng::Purpose::kUser);
    Vector x = vec2(0.5, 0.5);
    rng::Stream prior_stream(params.seed, rng::Purpose::kPrior);
    ParticleBelief belief = ParticleBelief::sample(s.problem.prior, n, prior_stream);
    std::printf("plan in the loop: N = %d, %d histories, L = %d, %d steps\n", n, histories, params.tree.horizon,
                steps);
    Plan plan;
    for (int t = 0; t < steps; ++t) {
      const auto key = static_cast<std::uint64_t>(t);
      plan = planner.plan(belief, key, t);                                          // decide
      x = s.problem.transition.sample(x, plan.action, sim);                        // act
      const Vector z = s.problem.observation.sample(x, sim);                       // observe
      rng::Stream filter_stream(params.seed, rng::Purpose::kTransition, {0, key});
      belief = particle_filter_step(belief, plan.action, z, s.problem.transition, s.problem.observation,
                                    filter_stream, s.problem.filter)
                   .posterior;                                                      // update
      const Vector m = belief.mean();
      std::printf("step %d: '%s' a = (%.2f, %.2f), certified = %s; true x = (%.2f, %.2f), belief mean = (%.2f, %.2f)\n",
                  t, plan.name.c_str(), plan.action[0], plan.action[1], plan.certified ? "yes" : "no", x[0], x[1],
                  m[0], m[1]);
    }
    std::printf("last statement: %s\n", plan.statement.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plan_in_the_loop: %s\nusage: ploss_example_plan_in_the_loop [N] [histories] [steps]\n",
                 e.what());
    return 2;
  }
}
