// The Z3 encoding of a job's precedence and level rules
// (docs/semantics.md#15-the-z3-encoding-in-brief):
// per scenario, a feasible schedule (a witness) or the reasons none exists from
// the unsat core, and the minimum-makespan nominal schedule. Z3 stays inside
// hrcplan::verify; this header does not expose it.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/scenario.hpp>

#include <optional>
#include <string>
#include <vector>

namespace hrcplan::verify {

struct ScheduledTask {
    TaskId task = no_task;
    ActorId actor = 0;
    double start = 0, end = 0;
};

struct ScheduleOptions {
    bool optimal = false;              ///< minimise the makespan (z3::optimize)
    std::optional<double> upper_bound; ///< a known makespan, e.g. the online scheduler's
    unsigned timeout_ms = 60000;       ///< the whole call: encoding and every query; 0: none
    bool smt2 = false;                 ///< also return the SMT-LIB text of the query
    bool minimize_core = true; ///< when infeasible: a minimal unsat core (fewer, sharper reasons)
};

struct ScheduleResult {
    bool feasible = false;
    bool proven_optimal = false; ///< with optimal: the solver proved it
    bool timed_out = false;
    std::vector<ScheduledTask> schedule; ///< the plan's tasks by start time
    double makespan = 0;
    std::vector<std::string> why; ///< when infeasible: the unsat core in the job's words
    std::string smt2;             ///< with smt2: the query, which `z3 FILE` answers the same way
};

/// Encodes the job in the scenario (one encode_* step per concern: plan,
/// precedence, admissibility and levels, actors, resources, durations; each
/// tracked by name) and asks Z3. Durations are counted in thousandths.
[[nodiscard]] ScheduleResult z3_schedule(const Job& job, const Scenario& scenario,
                                         const ScheduleOptions& options = {});

} // namespace hrcplan::verify
