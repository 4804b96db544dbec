// The Wilson score interval of a success rate: k successes in n trials, 95% (z = 1.96).
// Unlike the normal approximation it stays inside [0, 1] and is honest at k = 0 or k = n.
#pragma once

#include <cmath>
#include <utility>

namespace omni::robot {

inline std::pair<double, double> wilson_interval(int k, int n, double z = 1.96) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(k) / n, z2 = z * z / n;
  const double centre = (p + z2 / 2) / (1 + z2);
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4 * n)) / (1 + z2);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

}  // namespace omni::robot
