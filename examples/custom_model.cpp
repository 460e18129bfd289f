// The README's "How to add a model": a user-defined transition used with the library's filter,
// entropy reward and type-erased wrapper.
#include <ploss/ploss.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>

struct DriftingMotion {  // x' = x + a + drift + w, w ~ N(0, 0.09 I)
  int state_dim() const { return 2; }
  ploss::Vector sample(const ploss::Vector& x, const ploss::Vector& a, ploss::rng::Stream& s) const {
    ploss::Vector n(2);
    n << s.normal(), s.normal();  // draw only from s, in a fixed order
    return x + a + drift + 0.3 * n;
  }
  double log_pdf(const ploss::Vector& x_next, const ploss::Vector& x, const ploss::Vector& a) const {
    return -(x_next - x - a - drift).squaredNorm() / (2 * 0.09) - std::log(2 * std::numbers::pi * 0.09);
  }
  ploss::Vector drift = ploss::Vector::Constant(2, 0.1);
};
static_assert(ploss::TransitionModel<DriftingMotion>);

int main() {
  using namespace ploss;
  const DriftingMotion motion;
  const auto sensor = LinearGaussianObservation::identity(2, 0.2);
  rng::Stream prior_stream(1, rng::Purpose::kPrior);
  const auto b = ParticleBelief::sample(UniformBoxPrior(Vector::Zero(2), Vector::Ones(2)), 800, prior_stream);
  const Vector a = Vector::Constant(2, 1.0), z = Vector::Constant(2, 1.6);
  rng::Stream s1(1, rng::Purpose::kTransition), s2(1, rng::Purpose::kTransition);
  const FilterStep step = particle_filter_step(b, a, z, motion, sensor, s1);
  // The same model behind the run-time wrapper gives the same bits.
  const FilterStep step_any = particle_filter_step(b, a, z, AnyTransition(motion), AnyObservation(sensor), s2);
  const double H = particle_entropy(step, motion), H_any = particle_entropy(step_any, AnyTransition(motion));
  std::printf("custom model: entropy %.6f, through AnyTransition %.6f, %s\n", H, H_any,
              H == H_any ? "identical" : "DIFFERENT");
  return H == H_any ? 0 : 1;
}
