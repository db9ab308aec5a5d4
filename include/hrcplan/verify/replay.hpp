// Checking an alternative schedule against a job (docs/cli.md#hrcplan-replay): the
// first rule it breaks, with the tasks and times involved. Two independent
// checkers: a direct one through the core's definitions, and one by Z3 over the
// trace encoded as fixed facts; they must agree (tests/property/replay_properties).
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/scenario.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace hrcplan::verify {

/// One task run of a nominal schedule: it starts, it ends, it succeeds (or is abandoned).
struct TraceEntry {
    TaskId task = no_task;
    ActorId actor = 0;
    double start = 0, end = 0;
    std::size_t line = 0; ///< where it came from, for messages (0: unknown)
    /// Stopped at `end` because it was of no more use
    /// (docs/semantics.md#10-abandoned-tasks): it held its actor and resources and
    /// needed its precedence to start, but it is not done, and it may end before its
    /// duration is over.
    bool abandoned = false;
};

/// The rules a schedule can break, in the order they are reported when two
/// break at the same time.
enum class Rule {
    duration,      ///< end - start differs from the task's duration
    absent_actor,  ///< the actor is not present in the scenario
    wrong_actor,   ///< the task is not the actor's to do (kind or name)
    level,         ///< the human's level is below the task's level
    precedence,    ///< the task starts before its precedence holds on what ended
    actor_busy,    ///< one actor runs two tasks at once
    resource_busy, ///< one resource is held by two tasks at once
    alternatives,  ///< work on an alternative the schedule did not need, beside another
    unneeded,      ///< work on a task that no route from the final task names
    final_missing  ///< the final task is never done
};
[[nodiscard]] const char* to_string(Rule r) noexcept;

struct Violation {
    Rule rule = Rule::final_missing;
    double time = 0;           ///< when it breaks (infinity for final_missing)
    std::vector<TaskId> tasks; ///< the tasks involved, the one that breaks it first
    std::string message;       ///< in the job's words, with the times

    /// The order of reports: earliest first, then by rule, then by tasks.
    friend bool operator<(const Violation& a, const Violation& b);
};

struct TraceVerdict {
    std::vector<Violation> violations; ///< every rule broken, sorted
    std::string smt2; ///< Z3 only, when asked: the query (`z3` says unsat iff broken)
    [[nodiscard]] bool valid() const noexcept { return violations.empty(); }
    [[nodiscard]] const Violation* first() const noexcept {
        return violations.empty() ? nullptr : &violations[0];
    }
};

/// Directly, from the core's definitions: evaluate() for precedence, can_take()
/// for actors and levels, the choice points' exclusive sets for alternatives.
/// The trace has each task at most once (the trace reader rejects repeats).
[[nodiscard]] TraceVerdict check_trace(const Job& job, const Scenario& s,
                                       const std::vector<TraceEntry>& trace);

/// By Z3: the trace as fixed facts (in plan, start, end, actor of each task; the
/// scenario's presence and levels), every rule a tracked assertion; unsat cores
/// are taken and their members confirmed one by one until the rest is sat.
[[nodiscard]] TraceVerdict z3_check_trace(const Job& job, const Scenario& s,
                                          const std::vector<TraceEntry>& trace, bool smt2 = false);

/// The exclusive sets E(o,i) of every choice point
/// (docs/semantics.md#3-choice-points-cones-exclusive-sets-equivalent-tasks). A schedule
/// breaks the `alternatives` rule at o when it works on two of them and is still
/// a plan without the tasks of one: that work went into an equivalent path for
/// nothing (I1). The core never does it on jobs whose alternatives share no tasks.
struct ChoiceAlternatives {
    TaskId owner = no_task;
    std::string choice;                     ///< `T6 | T9`
    std::vector<std::string> alternative;   ///< `T6`, `T9`
    std::vector<std::vector<TaskId>> tasks; ///< E(o,i), sorted
};
[[nodiscard]] std::vector<ChoiceAlternatives> choice_alternatives(const Job& job);

} // namespace hrcplan::verify
