// A downstream user of the installed package: one filter step and its particle entropy.
#include <ploss/ploss.hpp>

#include <cstdio>

int main() {
  const ploss::LinearGaussianMotion motion(2, 0.1);
  const auto sensor = ploss::LinearGaussianObservation::identity(2, 0.2);
  ploss::rng::Stream s(1, ploss::rng::Purpose::kPrior);
  ploss::Vector lo(2), hi(2), a(2), z(2);
  lo << 0, 0;
  hi << 1, 1;
  a << 1, 0;
  z << 1.5, 0.5;
  const auto b = ploss::ParticleBelief::sample(ploss::UniformBoxPrior(lo, hi), 200, s);
  const auto step = ploss::particle_filter_step(b, a, z, motion, sensor, s);
  std::printf("ploss %s entropy %.6f\n", ploss::kVersion, ploss::particle_entropy(step, motion));
  return 0;
}
