#pragma once
// Problem and RewardSpec moved to their own module (problem/, below tree/ and simplify/;
// docs/ARCHITECTURE.md). This header keeps the old include path working.
#include "ploss/problem/problem.hpp"
