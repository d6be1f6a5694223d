#include "needle/optimize/lbfgs_minimiser.hpp"

#include <lbfgs.h>

#include <memory>

namespace needle {
namespace {

using Clock = std::chrono::steady_clock;

struct FreeDeleter {
  void operator()(lbfgsfloatval_t* p) const { lbfgs_free(p); }
};

// What the liblbfgs callbacks see.
struct Driver {
  WholeBodyObjective* objective = nullptr;
  Clock::time_point deadline;
  std::size_t iterations = 0;
  bool timed_out = false;
  const std::function<bool(const double*)>* stop = nullptr;
  int stop_every = 1;
  bool stopped = false;

  static lbfgsfloatval_t Evaluate(void* instance, const lbfgsfloatval_t* x, lbfgsfloatval_t* g,
                                  int /*n*/, lbfgsfloatval_t /*step*/) {
    return static_cast<Driver*>(instance)->objective->Evaluate(x, g);
  }
  static int Progress(void* instance, const lbfgsfloatval_t* x, const lbfgsfloatval_t*,
                      lbfgsfloatval_t, lbfgsfloatval_t, lbfgsfloatval_t, lbfgsfloatval_t, int, int,
                      int) {
    auto* self = static_cast<Driver*>(instance);
    ++self->iterations;
    if (self->stop && *self->stop && self->iterations % self->stop_every == 0 && (*self->stop)(x)) {
      self->stopped = true;
      return 1;
    }
    if (Clock::now() > self->deadline) {
      self->timed_out = true;
      return 1;  // non-zero cancels lbfgs()
    }
    return 0;
  }
};

}  // namespace

LbfgsOutcome MinimiseLbfgs(WholeBodyObjective& objective, double* x,
                           const WholeBodyOptimizerOptions& options, Clock::time_point deadline,
                           const std::function<bool(const double*)>& stop, int stop_every) {
  lbfgs_parameter_t param;
  lbfgs_parameter_init(&param);
  param.m = options.lbfgs_memory;
  param.epsilon = options.lbfgs_gradient_tolerance;
  param.past = options.lbfgs_past;
  param.delta = options.lbfgs_relative_decrease;
  param.max_iterations = options.max_iterations;
  param.max_linesearch = options.max_linesearch;
  param.linesearch = options.line_search == LineSearch::kMoreThuente
                         ? LBFGS_LINESEARCH_MORETHUENTE
                         : LBFGS_LINESEARCH_BACKTRACKING_STRONG_WOLFE;
  const int n = objective.variables();
  std::unique_ptr<lbfgsfloatval_t, FreeDeleter> buffer(lbfgs_malloc(n));
  for (int i = 0; i < n; ++i) buffer.get()[i] = x[i];
  Driver driver;
  driver.objective = &objective;
  driver.deadline = deadline;
  driver.stop = &stop;
  driver.stop_every = std::max(1, stop_every);
  LbfgsOutcome outcome;
  lbfgsfloatval_t value = 0.0;
  outcome.status = lbfgs(n, buffer.get(), &value, &Driver::Evaluate, &Driver::Progress, &driver, &param);
  for (int i = 0; i < n; ++i) x[i] = buffer.get()[i];
  outcome.iterations = driver.iterations;
  outcome.timed_out = driver.timed_out;
  outcome.stopped = driver.stopped;
  outcome.value = value;
  return outcome;
}

}  // namespace needle
