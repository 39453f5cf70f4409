// tools/experiment/learning_speed.h: how fast a cell of ours learns against the authors' runs of
// the same cell. A final score cannot tell a run that learned late from one that learned less, and
// on HalfCheetah the spread of the final scores over seeds comes mostly from when TRPO takes off
// (docs/results.md). Per run: the first step at which the mean of `window` consecutive
// evaluations reaches half-way from the authors' start (the mean over their runs of their first
// `window` evaluations) to their final score; then a Mann-Whitney U test of our steps against
// theirs, with runs that never get there ranked last.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace vild::experiment {

using Curve = std::pair<std::vector<double>, std::vector<double>>;  // steps, eval returns

struct LearningSpeed {
  double start = 0;                    // the authors' mean over their first `window` evaluations
  double level = 0;                    // half-way from start to their final mean (NaN: none)
  std::vector<double> ours, theirs;    // steps to the level per run; +inf: never reached
  double ours_median = 0, theirs_median = 0;
  double p = 0;                        // two-sided Mann-Whitney U test (NaN: untestable)
  bool exact = false;                  // p from the exact permutation distribution
};

/// NaN level (and p) when there are no reference runs or their final mean is not above their
/// start (a cell where the authors' method did not learn has no half-way point)
LearningSpeed learning_speed(const std::vector<Curve>& ours, const std::vector<Curve>& theirs,
                             double their_final_mean, std::size_t window);

/// the median (+inf counts as the largest value); NaN for an empty list
double median_of(std::vector<double> v);

/// "1.38M", "850k", "never" for +inf, "–" for NaN
std::string steps_text(double steps);

}  // namespace vild::experiment
