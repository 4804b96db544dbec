#include "loop/safety.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "omni/error.h"

namespace omni::robot {

const char* to_string(SafetyVerdict verdict) {
  switch (verdict) {
    case SafetyVerdict::kSafe: return "safe";
    case SafetyVerdict::kNonFinite: return "non-finite";
    case SafetyVerdict::kOutOfLimits: return "out of limits";
    case SafetyVerdict::kStepTooLarge: return "step too large";
  }
  return "?";
}

SafetyFilter::SafetyFilter(JointLimits limits) : limits_(std::move(limits)), last_safe_(limits_.size(), 0.0) {
  check(limits_.upper.size() == dof() && limits_.max_step.size() == dof(), "safety: limits do not cover every DOF");
}

void SafetyFilter::reset(std::span<const double> measured) {
  // (On the loop's path: no check() here, its message string would allocate on every call.)
  if (measured.size() != dof()) throw Error("safety: reset with the wrong size");
  std::copy(measured.begin(), measured.end(), last_safe_.begin());
  has_last_safe_ = true;
}

bool SafetyFilter::all_finite(std::span<const float> values) {
  return std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
}

SafetyVerdict SafetyFilter::verdict(std::span<const double> candidate, std::size_t& dof_index, double& value) const {
  for (std::size_t d = 0; d < dof(); ++d) {
    if (!std::isfinite(candidate[d])) return dof_index = d, value = candidate[d], SafetyVerdict::kNonFinite;
  }
  for (std::size_t d = 0; d < dof(); ++d) {
    if (candidate[d] < limits_.lower[d] || candidate[d] > limits_.upper[d]) {
      return dof_index = d, value = candidate[d], SafetyVerdict::kOutOfLimits;
    }
  }
  if (has_last_safe_) {
    for (std::size_t d = 0; d < dof(); ++d) {
      if (std::abs(candidate[d] - last_safe_[d]) > limits_.max_step[d]) {
        return dof_index = d, value = candidate[d], SafetyVerdict::kStepTooLarge;
      }
    }
  }
  return SafetyVerdict::kSafe;
}

SafetyVerdict SafetyFilter::filter(std::span<const double> candidate, std::span<double> out) {
  if (candidate.size() != dof() || out.size() != dof()) throw Error("safety: command with the wrong size");
  std::size_t bad_dof = 0;
  double bad_value = 0;
  const SafetyVerdict v = verdict(candidate, bad_dof, bad_value);
  ++counters_.checked;
  ++counters_.by_verdict[static_cast<std::size_t>(v)];
  if (v == SafetyVerdict::kSafe) {
    std::copy(candidate.begin(), candidate.end(), last_safe_.begin());
    has_last_safe_ = true;
  } else {
    counters_.last_verdict = v;
    counters_.last_dof = bad_dof;
    counters_.last_value = bad_value;
  }
  // Without any safe command yet (no reset) there is nothing to hold: out stays what
  // last_safe_ holds, zeros, and the caller must not send it (reset first).
  std::copy(last_safe_.begin(), last_safe_.end(), out.begin());
  return v;
}

std::string SafetyFilter::summary() const {
  char line[256];
  std::snprintf(line, sizeof line, "%llu of %llu rejected (non-finite %llu, out of limits %llu, step too large %llu)",
                static_cast<unsigned long long>(counters_.rejected()), static_cast<unsigned long long>(counters_.checked),
                static_cast<unsigned long long>(counters_.by_verdict[1]),
                static_cast<unsigned long long>(counters_.by_verdict[2]),
                static_cast<unsigned long long>(counters_.by_verdict[3]));
  std::string text = line;
  if (counters_.rejected() > 0) {
    std::snprintf(line, sizeof line, "; last: dof %zu = %g %s", counters_.last_dof, counters_.last_value,
                  to_string(counters_.last_verdict));
    text += line;
  }
  return text;
}

}  // namespace omni::robot
