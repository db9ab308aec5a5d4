// Static checks of a job definition (docs/checks.md#errors-and-warnings): reachability of
// tasks from the final task, feasibility of every scenario of the declared space
// by an exact fixpoint and, beside it, by Z3 asked whether a plan exists (a
// Boolean question, docs/semantics.md#check-asks-about-plans-not-time-issue-12), and
// admissibility of recovery paths (docs/checks.md#recovery-admissibility).
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/job.hpp>
#include <hrcplan/scenario.hpp>

#include <chrono>
#include <string>
#include <vector>

namespace hrcplan::verify {

/// Tasks achievable in s (docs/semantics.md#2-scenarios-admissibility-plans, choices ignored),
/// indexed by TaskId over the top-level tasks: admissible and with an achievable precedence. The
/// least fixpoint, computed in one pass in topological order: O(tasks + formula nodes).
[[nodiscard]] std::vector<bool> achievable_tasks(const Job& job, const Scenario& s);

/// A scenario has a feasible plan iff the final task is achievable in it.
[[nodiscard]] bool feasible(const Job& job, const Scenario& s);

/// Why the final task cannot be reached in s: the inadmissible tasks that block
/// every way to it, deduplicated, in definition order (`B needs R (absent)`).
[[nodiscard]] std::vector<std::string> blocking_reasons(const Job& job, const Scenario& s,
                                                        const std::vector<bool>& achievable);

struct InfeasibleClass {
    Scenario scenario;            ///< a maximal infeasible scenario
    bool has_lower = false;       ///< other scenarios below it (all infeasible too)
    std::vector<std::string> why; ///< blocking_reasons
};

/// Every maximal infeasible scenario of the declared space: each names a class
/// (it and every scenario with fewer actors or lower levels). Richest first.
[[nodiscard]] std::vector<InfeasibleClass> infeasible_scenarios(const Job& job);

/// Tasks that no route from the final task reaches (nothing the final task needs
/// depends on them), top-level, in definition order. O(n + e), Boost.Graph BFS.
[[nodiscard]] std::vector<TaskId> unreachable_tasks(const Job& job);

/// Jobs up to this many tasks also get the relevance warnings (by Z3).
inline constexpr std::size_t relevance_limit = 2000;

/// Jobs up to this many tasks get the per-scenario feasibility by Z3 as well as
/// by the fixpoint: a Boolean question about plans, linear in the job
/// (docs/semantics.md#check-asks-about-plans-not-time-issue-12), so the bound is generous.
inline constexpr std::size_t z3_task_limit = 100000;

/// At most this many scenarios are each checked by Z3 as well as by the fixpoint.
inline constexpr std::size_t z3_scenario_limit = 256;

/// One scenario of the declared space, judged twice: by the fixpoint
/// (achievable_tasks) and by Z3 asked whether a plan exists (the Boolean question; no
/// times: docs/semantics.md#check-asks-about-plans-not-time-issue-12), which gives a plan, run here
/// as a list schedule (the witness), or, from a minimised unsat core, the reasons in the job's
/// words.
struct ScenarioVerdict {
    Scenario scenario;
    bool fixpoint = false; ///< feasible by the fixpoint
    bool z3 = false;       ///< feasible by Z3 (ignore when timed_out)
    bool timed_out = false;
    std::vector<std::string> why;                    ///< Z3's core, when infeasible
    double makespan = 0;                             ///< of the witness
    std::vector<std::pair<TaskId, ActorId>> witness; ///< by start time
    std::vector<double> start;                       ///< per witness entry
    std::string smt2;                                ///< with smt2
};

/// Every scenario of the declared space (richest first), when there are at most
/// z3_scenario_limit; otherwise empty. One encoding of the job serves every
/// scenario, each as assumptions on its presence and level literals.
[[nodiscard]] std::vector<ScenarioVerdict> scenario_verdicts(const Job& job, bool smt2 = false,
                                                             unsigned timeout_ms = 10000);

/// All of the above as diagnostics: unreachable tasks (warning), tasks in no
/// minimal plan (warning, by Z3, up to relevance_limit tasks), infeasible
/// scenarios (error; the reason from Z3's unsat core when the space is small
/// enough, and an error if Z3 and the fixpoint ever disagree), recovery paths not admissible where
/// their task can run (error), and a warning when the scenario space is too large to enumerate.
[[nodiscard]] Diagnostics check_job(const Job& job);
/// check_job()'s errors alone, as verify counts them: the warnings' checks
/// (unreachable, irrelevant: a Z3 query a task) are not run, and Z3's scenario
/// checks get what is left of `deadline` (verify --max-time).
[[nodiscard]] std::size_t static_error_count(const Job& job,
                                             std::chrono::steady_clock::time_point deadline);

} // namespace hrcplan::verify
