#pragma once
// L-BFGS (liblbfgs, Nocedal's limited-memory BFGS with the More-Thuente line search) on a
// WholeBodyObjective, with a wall-clock deadline checked at every iteration. Shared by Base-B
// (whole_body_optimizer.hpp) and whole-body smoothing (smooth/smooth.hpp).
#include <chrono>
#include <cstddef>
#include <functional>

#include "needle/optimize/whole_body_objective.hpp"
#include "needle/optimize/whole_body_optimizer.hpp"

namespace needle {

struct LbfgsOutcome {
  int status = 0;              // liblbfgs's return code
  std::size_t iterations = 0;  // of this call
  bool timed_out = false;      // the deadline stopped it
  double value = 0.0;          // objective at the returned x
  bool stopped = false;        // by the stop predicate
};

// Minimises objective over x (objective.variables() entries, updated in place) with the
// L-BFGS settings of `options` (lbfgs_*, max_iterations, max_linesearch, line_search). With a
// `stop` predicate, it also stops at the first iterate (tested every stop_every iterations)
// for which it returns true: a re-planning that only has to pass its certificate (window.hpp)
// need not converge on the jerk and time terms.
LbfgsOutcome MinimiseLbfgs(WholeBodyObjective& objective, double* x,
                           const WholeBodyOptimizerOptions& options,
                           std::chrono::steady_clock::time_point deadline,
                           const std::function<bool(const double*)>& stop = nullptr, int stop_every = 1);

}  // namespace needle
