// Algorithm 1 on the paper's beacon scenario 1 at a reduced size, from one library call: per n,
// Delta*, the PLoss TDF and beta at Delta* and 0.5 Delta*, coverage, and the measured speedup of
// the simplified returns beside the predicted N^2 / (n^2 m) (eq:speedup).
//
//   ploss_example_characterize_beacons [N] [histories] [m] [threads]   (defaults 600 100 20 0)
#include <ploss/ploss.hpp>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  using namespace ploss;
  try {
    Scenario s = beacon_scenario1();
    s.params.particles = argc > 1 ? std::stoi(argv[1]) : 600;
    s.params.tree.root_observations = argc > 2 ? std::stoi(argv[2]) : 100;
    s.params.simplification.repetitions = argc > 3 ? std::stoi(argv[3]) : 20;
    s.params.threads = argc > 4 ? std::stoi(argv[4]) : 0;
    s.params.simplification.n = {150, 100, 50, 25};
    const Characterization c = characterize(s.problem, s.pi, s.pi_prime, s.params);
    std::printf("beacons scenario 1: N = %d, %d pairs, L = %d, m = %d, alpha = %g, z = %g\n", s.params.particles,
                c.pairs, s.params.tree.horizon, s.params.simplification.repetitions, c.alpha, c.z);
    std::printf("tree %.2f s, original returns %.2f s, total %.2f s\n", c.time_tree_s, c.time_original_s, c.time_total_s);
    std::printf("%5s %8s %10s %9s %10s %9s %9s %9s %10s %10s\n", "n", "Delta*", "P(L>D*/2)", "beta", "P(L>D*)",
                "beta", "cover", "cover'", "speedup", "predicted");
    for (const auto& l : c.levels)
      std::printf("%5d %8.3f %10.3f %9.3f %10.3f %9.3f %9.3f %9.3f %10.1f %10.1f\n", l.n, l.delta_star, l.ploss_tdf_half,
                  l.beta_half, l.ploss_tdf_star, l.beta_star, l.coverage, l.coverage_prime, l.speedup_measured,
                  l.speedup_predicted);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "characterize_beacons: %s\n", e.what());
    return 2;
  }
  return 0;
}
