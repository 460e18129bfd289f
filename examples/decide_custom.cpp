// docs/TUTORIAL.md, as a program: a user-defined model (a 1-D drone whose altimeter is precise
// near the ground and poor high up), four candidate plans — three open-loop and one closed-loop —
// and a decision with a chosen guarantee: "the chosen plan loses more than Delta against any
// alternative with probability at most risk".
//
//   ploss_example_decide_custom [particles] [histories] [delta]     (defaults 600 200 2.5)
#include <ploss/ploss.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

namespace {
using namespace ploss;

// Step 1: the models. A transition and an observation are small value types with two or three
// const functions; the random stream is passed in.
struct Climb {  // x' = x + a + N(0, 0.05): altitude in metres
  int state_dim() const { return 1; }
  Vector sample(const Vector& x, const Vector& a, rng::Stream& s) const {
    Vector y = x + a;
    y[0] += std::sqrt(0.05) * s.normal();
    return y;
  }
  double log_pdf(const Vector& y, const Vector& x, const Vector& a) const {
    const double r = y[0] - x[0] - a[0];
    return -r * r / (2 * 0.05) - 0.5 * std::log(2 * std::numbers::pi * 0.05);
  }
  // Optional: declaring the isotropic Gaussian form lets the entropy kernel take its fast path.
  std::optional<double> isotropic_variance() const { return 0.05; }
  Vector mean(const Vector& x, const Vector& a) const { return x + a; }
};

struct Altimeter {  // z = x + N(0, v(x)), v grows with the altitude
  int state_dim() const { return 1; }
  int obs_dim() const { return 1; }
  static double variance(const Vector& x) { return 0.01 + 0.05 * x[0] * x[0]; }
  Vector sample(const Vector& x, rng::Stream& s) const {
    Vector z = x;
    z[0] += std::sqrt(variance(x)) * s.normal();
    return z;
  }
  double log_pdf(const Vector& z, const Vector& x) const {
    const double v = variance(x), r = z[0] - x[0];
    return -r * r / (2 * v) - 0.5 * std::log(2 * std::numbers::pi * v);
  }
};

Vector v1(double a) {
  Vector v(1);
  v << a;
  return v;
}
}  // namespace

int main(int argc, char** argv) {
  try {
    // Step 2: the problem: models, prior of the root belief, reward (-H: seek information).
    Problem problem{Climb{}, Altimeter{}, UniformBoxPrior(v1(2.0), v1(4.0)), RewardSpec::entropy(), ParticleFilterParams{},
                    "drone"};

    // Step 3: the candidates. Open loop: a sequence of actions; closed loop: a function of the
    // belief and the depth (here: descend to 1 m, then hold).
    const int L = 4;
    std::vector<Policy> candidates = {
        Policy::open_loop(std::vector<Vector>(L, v1(-0.5)), "descend"),
        Policy::open_loop(std::vector<Vector>(L, v1(0.0)), "hold"),
        Policy::open_loop(std::vector<Vector>(L, v1(0.5)), "climb"),
        Policy::closed_loop([](const ParticleBelief& b, int) { return v1(std::clamp(1.0 - b.mean()[0], -0.5, 0.5)); }, 1,
                            "descend-to-1m (closed loop)", L)};

    // Step 4: the decision settings.
    DecisionParams p;
    p.particles = argc > 1 ? std::stoi(argv[1]) : 600;
    p.tree.horizon = L;
    p.tree.root_observations = argc > 2 ? std::stoi(argv[2]) : 200;
    p.levels = {10, 30, 60};
    p.repetitions = 20;
    p.delta = argc > 3 ? std::stod(argv[3]) : 2.5;
    p.risk = 0.3;
    p.validate = true;  // also compute the original returns, to check the claim offline
    // The rule (and so the statement): objective (the default), paper, elimination or exact.
    if (argc > 4) p.guarantee = decision_guarantee(argv[4]);

    // Step 5: decide and read the result.
    const Decision d = decide(problem, candidates, p);
    for (const auto& lv : d.levels) {
      std::printf("%-58s", lv.stage.c_str());
      if (!lv.skipped) std::printf(" best %-12s", d.names[lv.chosen].c_str());
      std::printf("%s\n", lv.accepted ? " certified" : "");
    }
    std::printf("decision (%s): %s\n", to_string(d.guarantee).c_str(), d.statement.c_str());
    std::printf("validation: best with N particles '%s'; realized loss %.3f; guarantee %s; speedup %.1fx\n",
                d.names[d.original_best].c_str(), d.realized_loss, d.guarantee_held ? "held" : "failed", d.speedup);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "decide_custom: %s\n", e.what());
    return 2;
  }
}
