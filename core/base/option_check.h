#pragma once
// What an options struct's check() uses to refuse a value its algorithm cannot work with: an
// Error naming the parameter as the CLI does ("dense.window_radius") and the rule, with the value.
// These are the algorithms' preconditions, wider than the stages' parameter ranges (which say what
// is sensible to offer a user): a direct caller of runPatchMatch gets the same refusal as the CLI.
#include <string>

#include "base/error.h"
#include "base/hash.h"

namespace parallax {

inline void requireThat(bool ok, const std::string& field, const std::string& rule, double value) {
  if (!ok) throw Error(field, "must be " + rule + " (is " + keyNumber(value) + ")");
}
inline void requireAtLeast(const std::string& field, double value, double lo) {
  requireThat(value >= lo, field, "at least " + keyNumber(lo), value);
}
inline void requirePositive(const std::string& field, double value) { requireThat(value > 0, field, "above 0", value); }
inline void requireBetween(const std::string& field, double value, double lo, double hi) {
  requireThat(value >= lo && value <= hi, field, "between " + keyNumber(lo) + " and " + keyNumber(hi), value);
}

}  // namespace parallax
