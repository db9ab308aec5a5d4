// check's question to Z3 (docs/semantics.md#check-asks-about-plans-not-time-issue-12):
// does a scenario have a plan? One Boolean encoding of the job for every
// scenario: x_t (t is in the plan), on_{t,a} (actor a does t), presence and
// level literals; a scenario is a set of assumptions on the presence and level
// literals, and each rule is guarded by a literal that is assumed too, so that
// an unsat core names the rules in the job's words. No times, no overlaps:
// schedule's timed encoding (z3_schedule.cpp) keeps those. Internal to
// hrcplan::verify.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/scenario.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace hrcplan::verify::detail {

struct PlanAnswer {
    enum class Verdict { feasible, infeasible, unknown };
    Verdict verdict = Verdict::unknown;
    /// feasible: a plan as the model has it, pruned to the tasks the final task
    /// needs through the operands the model satisfies, each with its actor, in
    /// topological order
    std::vector<std::pair<TaskId, ActorId>> plan;
    /// infeasible: the unsat core in the job's words, the inadmissible tasks
    /// (`T2 needs R (absent)`) first, then the rules, each sorted
    std::vector<std::string> why;
    std::string smt2; ///< with smt2: the query with the scenario as facts
};

class PlanSat {
  public:
    /// Encodes the job once. timeout_ms: per check, 0 for none.
    explicit PlanSat(const Job& job, unsigned timeout_ms = 0);
    ~PlanSat();
    PlanSat(const PlanSat&) = delete;
    PlanSat& operator=(const PlanSat&) = delete;

    /// The scenario as assumptions on the one solver.
    [[nodiscard]] PlanAnswer check(const Scenario& s, bool smt2 = false);

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// A plan run as a list schedule, in the plan's (topological) order: each task
/// starts when the tasks its precedence needs have ended and its actor and its
/// resources are free. Every plan serialises
/// (docs/semantics.md#check-asks-about-plans-not-time-issue-12), so this is a
/// valid timed schedule; sorted by start.
[[nodiscard]] std::vector<ScheduledTask>
list_schedule(const Job& job, const std::vector<std::pair<TaskId, ActorId>>& plan);

} // namespace hrcplan::verify::detail
