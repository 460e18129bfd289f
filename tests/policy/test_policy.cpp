// Policies: open-loop sequences and closed-loop functions behind one contract.
#include <gtest/gtest.h>

#include "ploss/core/error.hpp"
#include "ploss/policy/policy.hpp"

using ploss::Policy;
using ploss::Vector;

TEST(Policy, OpenLoopReturnsTheSequence) {
  Vector a(2), b(2);
  a << 1, 0;
  b << 0, 1;
  const Policy p = Policy::open_loop({a, a, b}, "abc");
  const ploss::ParticleBelief belief(3, 2);
  EXPECT_TRUE(p.is_open_loop());
  EXPECT_EQ(p.horizon(), 3);
  EXPECT_EQ(p.action(belief, 0), a);
  EXPECT_EQ(p.action(belief, 2), b);
  EXPECT_THROW(p.action(belief, 3), ploss::Error);  // past the end
  Vector c(3);
  c << 1, 2, 3;
  EXPECT_THROW(Policy::open_loop({a, c}), ploss::Error);  // mixed dimensions
  EXPECT_THROW(Policy::open_loop({}), ploss::Error);
}

TEST(Policy, ClosedLoopCallsTheFunctionAndChecksItsAnswer) {
  const Policy p = Policy::closed_loop([](const ploss::ParticleBelief& b, int depth) -> Vector {
    return b.mean() * static_cast<double>(depth);
  }, 2);
  Eigen::MatrixXd x(2, 2);
  x << 1, 2, 3, 4;
  const ploss::ParticleBelief belief(x);
  EXPECT_FALSE(p.is_open_loop());
  EXPECT_TRUE(p.action(belief, 2).isApprox(Vector(2 * belief.mean()), 1e-15));
  const Policy bad = Policy::closed_loop([](const ploss::ParticleBelief&, int) -> Vector { return Vector::Zero(3); }, 2);
  EXPECT_THROW(bad.action(belief, 0), ploss::Error);
  EXPECT_THROW(Policy::closed_loop({}, 2), ploss::Error);
}
