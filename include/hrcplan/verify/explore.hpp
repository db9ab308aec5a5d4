// The explicit-state explorer of the core itself (docs/semantics.md#11-invariants-i1-i7 and
// docs/semantics.md#12-the-environment-of-verification):
// every run of the online scheduler under an environment that, for each running
// task, chooses success or a failure of a kind the job handles, within a failure
// bound K, and may take an optional actor away mid-job. States are the core's
// immutable values, hashed by an abstraction of them
// (docs/verification.md#the-state-abstraction-both-engines-hash); the properties I1-I7 are checked
// on every transition.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/scenario.hpp>
#include <hrcplan/scheduler.hpp>
#include <hrcplan/state.hpp>

#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace hrcplan::verify {

/// How far a search is, for a progress line (ExploreOptions::progress).
struct ExploreProgress {
    std::size_t states = 0, transitions = 0, depth = 0;
    double seconds = 0;
    std::size_t resident_bytes = 0; ///< the whole process's
};

/// The core's transitions as the explorer takes them. `verify` always runs the
/// core's own (the members empty). The verifier's own tests plant faults through
/// them (tests/unit/verifier_faults_test.cpp), so that every property the explorer
/// checks is seen to fire on a core that breaks it, and not only through the
/// agreement of two engines (issue 32). Used by explore() and its counterexample's
/// events; the failure sets and the distributed search take the core's.
struct CoreSteps {
    /// One start of the scheduler, as schedule_step(); nothing when none is due.
    std::function<std::optional<Scheduled>(const State&)> step;
    /// An environment event, as observe().
    std::function<Result<State>(const State&, const Event&)> observe;
};

struct ExploreOptions {
    int max_failures = 2;       ///< K: failures and actor losses of one run together
    bool actor_loss = true;     ///< optional actors may be lost while something runs
    std::size_t max_states = 0; ///< stop (verdict unknown) beyond this many states; 0: no bound
    /// Stop (verdict unknown) when the process's resident memory passes this many
    /// bytes; 0: default_memory_bound(). The address-space limit (ulimit -v) is
    /// respected as well. The search ends with what it found, never killed.
    std::size_t max_memory = 0;
    /// Stop (verdict unknown) at this moment; max(): no bound. verify's --max-time
    /// sets one deadline for every search of the run.
    std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
    /// Hash compaction (as SPIN's -DHC): store a 64-bit fingerprint of each state
    /// instead of the state, and no trace: 6-8 bytes a state (the buckets' index
    /// carries the fingerprint's bits they do not store; docs/verification.md). Two
    /// states with one fingerprint make the search miss the second, with at most
    /// ExploreResult::omission_probability. A violation is searched for again with
    /// the trace, which gives its events: a violated run takes up to twice as long.
    bool compact = false;
    /// Symmetry reduction between interchangeable actors
    /// (docs/verification.md#symmetry-reduction). Off: the state count is the
    /// abstraction's own, which SPIN's must match.
    bool symmetry = true;
    /// Dead-task reduction (docs/verification.md, "Dead tasks"): tasks that nothing
    /// will read again (not running, not a goal, every task that names them done) are
    /// left out of a state's key, so that runs that differ only in how finished work
    /// went are one state. Off: the abstraction's own state count.
    bool dead_tasks = true;
    unsigned threads = 1; ///< workers expanding each BFS level
    /// Called about every progress_interval seconds while the search runs (from a
    /// worker thread), and at the end of a BFS level at the earliest.
    std::function<void(const ExploreProgress&)> progress;
    double progress_interval = 1.0;
    /// Called with every state the search stores, the initial one first (from a
    /// worker thread; in BFS order when threads == 1). For tests and coverage
    /// tools; not called by the distributed search.
    std::function<void(const State&)> visit;
    /// The transitions explored: the core's when empty (fault injection for tests).
    CoreSteps core;
};

/// Half of the machine's memory, and at most 80% of the address-space limit.
[[nodiscard]] std::size_t default_memory_bound();

enum class Property {
    needed,      ///< I1: a task starts only while needed
    recovery,    ///< I2: recovery keeps the final task reachable
    progress,    ///< I3: no deadlock
    safety,      ///< I4: actors, resources, precedence, availability, levels
    level_rule,  ///< I5
    termination, ///< I6: every run ends
    resilience   ///< I7: every run ends with the final task done
};
[[nodiscard]] const char* to_string(Property p) noexcept;
[[nodiscard]] const char* describe(Property p) noexcept;

/// One environment move: a monitor event (scheduler.hpp's Event).
struct Counterexample {
    Property property = Property::resilience;
    std::string message; ///< what broke, in the job's words
    Scenario scenario;
    std::vector<Event> events; ///< from the start; the core replays them
};

struct ExploreResult {
    Scenario scenario;
    std::size_t states = 0; ///< distinct abstract states (after each schedule()), up to symmetry
    std::size_t transitions = 0;
    std::size_t finished = 0;  ///< end states with the final task done
    std::size_t max_depth = 0; ///< events on the longest run
    bool complete = true;      ///< false: a bound stopped the search (see stopped), verdict unknown
    std::string stopped;       ///< when not complete: which bound, in words
    double seconds = 0;
    /// The process's peak resident memory during the search, less what it was at
    /// its start: the visited set, the trace and the two BFS levels' states.
    std::size_t memory_bytes = 0;
    /// What stays for every state: the visited set (packed keys, or fingerprints)
    /// and the trace (parent and move, 8 bytes; compact: only in the search again
    /// for a violation's events). stored_bytes / states is the figure to compare
    /// with SPIN's bytes a state.
    std::size_t stored_bytes = 0;
    bool compact = false;            ///< hash compaction was on
    double omission_probability = 0; ///< compact: bound on the chance that a state was missed
    std::size_t symmetry_classes =
        0;                   ///< interchangeable actor classes the reduction used (0: none)
    bool dead_tasks = false; ///< the dead-task reduction was on
    unsigned threads = 1;
    std::optional<Counterexample> violation; ///< the first found, on a shortest run (BFS)
};

/// Every run of the core from `s`, breadth first. The environment
/// (docs/semantics.md#12-the-environment-of-verification): a running task succeeds; fails
/// restorably when it has retries (the job handles it); fails non-restorably when
/// handles_non_restorable();
/// an optional present actor is lost while something runs. Failures and losses
/// together stay within K. Time O(states x moves a state x (observe + schedule));
/// memory: the visited set and the trace (stored_bytes) and one BFS level's states.
[[nodiscard]] ExploreResult explore(const Job& job, const Scenario& s,
                                    const ExploreOptions& options = {});

/// docs/semantics.md#12-the-environment-of-verification: the job handles a non-restorable failure
/// of running task x when x declares a correct path, or when the job can still finish without x
/// (every goal stays achievable with x failed). Only such failures are the
/// environment's moves for I7; the others are failure-set findings.
[[nodiscard]] bool handles_non_restorable(const State& s, NodeId x);

/// The abstraction of a state that the explorer hashes: the graph's recovery
/// copies (by name), per node status, actor, failures, restores and corrections,
/// every choice's alternative, the actors present and their levels.
[[nodiscard]] std::string state_key(const State& s);

/// A single point of failure (docs/semantics.md#13-single-points-of-failure): a task whose
/// non-restorable failure alone, in the nominal timed run of a scenario, blocks the job.
struct SinglePoint {
    TaskId task = no_task;
    Scenario scenario;
    std::string why; ///< the block, in the job's words
};
/// Every task, in definition order, with the first scenario (richest first) in
/// which it is one; among `scenarios` when given (verify --level/--without),
/// else the whole declared space.
[[nodiscard]] std::vector<SinglePoint>
single_points_of_failure(const Job& job, const std::vector<Scenario>& scenarios = {});
/// The same, stopped when `deadline` passes: `complete` says whether every task
/// was checked in every scenario (what was found before is kept).
[[nodiscard]] std::vector<SinglePoint>
single_points_of_failure(const Job& job, const std::vector<Scenario>& scenarios,
                         std::chrono::steady_clock::time_point deadline, bool& complete);

/// A counterexample's events replayed through the core, as a timeline: one line
/// per event with the tasks the scheduler started after it. Returns the state
/// reached and whether every event fitted.
struct Replayed {
    std::vector<std::string> lines;
    bool fits = true;
    std::optional<std::string> blocked; ///< at the end
    bool finished = false;
};
[[nodiscard]] Replayed replay_events(const Job& job, const Scenario& s,
                                     const std::vector<Event>& events, int max_failures);

} // namespace hrcplan::verify
