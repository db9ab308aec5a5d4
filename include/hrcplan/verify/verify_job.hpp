// The whole verification of a job as one call (what `hrcplan verify` does),
// with the result as data: for every scenario of the declared space (or the
// ones given), the core's explorer and SPIN on the exported Promela model, their
// agreement, the verdict, the single points of failure and the minimal failure
// sets, and the counterexamples as the core's events, which `observe` replays.
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/job.hpp>
#include <hrcplan/scenario.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/failure_sets.hpp>
#include <hrcplan/verify/spin.hpp>

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace hrcplan::verify {

class Exchange; // hrcplan/verify/distributed.hpp

/// What a search established. `violated` is established by a counterexample
/// (even when the search did not cover everything); `holds` only by a complete
/// search; everything else is `incomplete`.
enum class Verdict { holds, violated, incomplete };
[[nodiscard]] const char* to_string(Verdict v) noexcept; ///< "holds", "violated", "incomplete"

/// The two engines: the core's own explorer (explore()) and SPIN (spin_verify()).
enum class Engine { explore, spin };
[[nodiscard]] const char* to_string(Engine e) noexcept; ///< "explore", "spin"

/// Where one scenario's explorer search is (VerifyOptions::progress).
struct VerifyProgress {
    std::size_t scenario = 0;  ///< index into VerifyReport::scenarios
    std::size_t scenarios = 0; ///< how many there are
    bool done = false;         ///< this scenario's search has ended (`search` is then empty)
    ExploreProgress search;
};

/// What to verify, and how.
struct VerifyOptions {
    int max_failures = 2;   ///< K: failures and losses of optional actors of one run together
    bool actor_loss = true; ///< optional actors may be lost while something runs
    bool explore = true;    ///< run the core's explorer on every scenario
    bool spin = true; ///< run SPIN on one model of every scenario (spin_missing() must be nullopt)
    /// The scenarios; empty: every scenario of the declared space, when there are
    /// at most max_scenarios (else nothing is verified: VerifyReport::why says so).
    std::vector<Scenario> scenarios;
    std::size_t max_scenarios = 4096;
    /// Hash compaction: the explorer stores 64-bit fingerprints (the report bounds
    /// the probability that a state was missed), SPIN's pan is built with -DHC4.
    bool compact = false;
    bool symmetry = true;   ///< the explorer's symmetry reduction between interchangeable actors
    bool dead_tasks = true; ///< the explorer's dead-task reduction (ExploreOptions::dead_tasks)
    bool spin_bitstate = false;  ///< SPIN: bitstate search; a clean result is incomplete
    std::string spin_work_dir;   ///< keep SPIN's files here; empty: a temporary directory
    unsigned spin_max_depth = 0; ///< pan -m; 0: SpinOptions' default
    /// Explorer workers; 0: every core. Scenarios run in parallel, one worker each,
    /// or one scenario's BFS levels get several workers when there are fewer
    /// scenarios than workers.
    unsigned threads = 0;
    /// The explorer (and the failure-set search) stops, verdict incomplete, past
    /// this resident memory in bytes; 0: default_memory_bound().
    std::size_t max_memory = 0;
    /// The explorer (and the failure-set search) stops, verdict incomplete, past
    /// this many states a scenario; 0: no bound.
    std::size_t max_states = 0;
    /// Every search of the run (the explorer's, SPIN's, the failure sets') stops,
    /// verdict incomplete, once this many seconds have passed since verify_job
    /// began; 0: no bound.
    double max_seconds = 0;
    /// SPIN beside the explorer gets at most max(spin_budget_floor, spin_budget_factor
    /// x the explorer's wall time) seconds, from its start (within max_seconds):
    /// stopped there, the explorer decides and the report says so
    /// (docs/verification.md#spins-budget). spin_budget_seconds > 0 is a fixed budget
    /// instead; factor 0 and seconds 0: no budget. SPIN alone has none.
    double spin_budget_factor = 50;
    double spin_budget_floor = 120;
    double spin_budget_seconds = 0;
    /// Also the single points of failure and the minimal failure sets (findings).
    bool failure_sets = true;
    /// Single points of failure and failure sets are errors (VerifyReport::ok and
    /// the severity of their findings), not warnings.
    bool strict = false;
    /// Called about once a second during each scenario's explorer search, and
    /// once with `done` when it ends, from the worker threads (possibly several at
    /// once: it must be thread-safe).
    std::function<void(const VerifyProgress&)> progress;
    /// The distributed mode (explore_distributed()): each scenario's explorer
    /// search is spread over this group's processes, one scenario after another.
    /// Every member calls verify_job with the same job and options; every member
    /// gets the explorer's results; only rank 0 searches the failure sets. Needs
    /// `spin` off. Not owned.
    Exchange* group = nullptr;
    /// Fault injection for the verifier's own tests (issue 32): the explorer's
    /// transitions (ExploreOptions::core) and a rewrite of SPIN's model text
    /// (SpinOptions::rewrite_model). Empty in every real run.
    CoreSteps core;
    std::function<void(std::string& model)> spin_model_fault;
};

/// One engine's search of one scenario.
struct EngineResult {
    Engine engine = Engine::explore;
    bool holds = true;    ///< no violation was found
    bool complete = true; ///< false: a bound stopped the search (see note)
    std::string note;     ///< incomplete: which bound, in words
    std::size_t states = 0;
    std::size_t transitions = 0;
    double seconds = 0;
    std::size_t memory_bytes = 0;        ///< peak resident memory the search added
    std::size_t stored_bytes = 0;        ///< visited set and trace (ExploreResult::stored_bytes)
    std::vector<std::string> reductions; ///< "symmetry", "hash-compaction"
    double omission_probability =
        0; ///< hash compaction: bound on the chance that a state was missed
    unsigned threads = 1;
    int processes = 1; ///< the distributed mode: the processes of the search
    std::optional<Counterexample> counterexample; ///< the first found, on a shortest run
    /// violated with a counterexample, else incomplete when not complete, else holds.
    [[nodiscard]] Verdict verdict() const noexcept;
    /// stored_bytes / states; 0 without states.
    [[nodiscard]] double bytes_per_state() const noexcept;
};

/// One scenario and its engines' searches (today the explorer's: SPIN checks
/// every scenario in one model, VerifyReport::spin).
struct ScenarioResult {
    Scenario scenario;
    std::vector<EngineResult> engines;
};

/// A counterexample and the engine that found it.
struct FoundCounterexample {
    std::string engine; ///< "explore", or "spin" (then SpinResult::failed_search says which search)
    const Counterexample* counterexample = nullptr;
};

/// Everything verify_job established, as data.
struct VerifyReport {
    int max_failures = 2;
    bool actor_loss = true;
    /// Errors of check_job(): reported, not a reason to stop (the runs show what they do).
    std::size_t static_errors = 0;
    std::vector<ScenarioResult> scenarios; ///< in the order verified
    std::optional<SpinResult> spin;        ///< when SPIN was asked for
    /// SPIN established something (it ran; a model beyond its limits or a failed
    /// compile did not): otherwise, with the explorer beside it, the explorer decides.
    bool spin_ran = false;
    /// SPIN's verdict counts: it finished, or it found a counterexample, or it ran
    /// alone. SPIN stopped part way (its memory, --max-time) beside the explorer
    /// decides nothing, as one that could not run.
    bool spin_decided = false;
    /// SPIN and the explorer both finished, so that their verdicts were compared
    /// (engines_agree says how).
    bool engines_compared = false;
    std::size_t explored = 0; ///< the explorer's states over every scenario
    bool reduced = false; ///< the explorer used a reduction somewhere (state counts not comparable)
    double omission_probability = 0; ///< the explorer's, summed over scenarios
    /// Where both engines hold completely without reductions, SPIN stored the
    /// explorer's states plus two.
    bool states_agree = true;
    /// The state counts were compared: both engines finished and held, and the
    /// explorer used no reduction (else states_agree says nothing).
    bool states_compared = false;
    bool engines_agree = true; ///< same verdict, and states_agree
    bool holds = true;         ///< no engine that decided found a violation
    bool complete = true;      ///< every search that decided was complete
    /// The overall verdict: violated when a counterexample was found; holds only
    /// when every search that decided was complete and, where both engines
    /// finished, they agree; else incomplete.
    Verdict verdict = Verdict::holds;
    std::string why; ///< incomplete: why, in words
    std::vector<SinglePoint> single_points;
    bool single_points_complete = true; ///< every task checked (false: the time bound stopped it)
    std::vector<FailureSetsResult> failure_sets; ///< per scenario, in the order of `scenarios`
    bool failure_sets_complete = true;
    /// Every counterexample, single point of failure and failure set as a
    /// diagnostic at the task it is about (counterexamples are errors; the others
    /// warnings, errors under VerifyOptions::strict).
    Diagnostics findings;
    /// The verdict holds, and under strict there are no single points of failure
    /// and no failure sets.
    bool ok = true;

    [[nodiscard]] bool has_findings() const noexcept;
    /// The explorer's per scenario, then SPIN's; valid while the report lives.
    [[nodiscard]] std::vector<FoundCounterexample> counterexamples() const;
};

/// Verifies `job` (VerifyOptions): check_job() for the static errors; the
/// explorer on every scenario (explore(), or explore_distributed() with a group);
/// SPIN on one model of them (spin_verify()); single_points_of_failure() and
/// minimal_failure_sets() on every scenario.
///
/// Costs: the explorer's, summed over scenarios, O(states x moves a state x
/// (observe + schedule)), spread over `threads` workers, with its memory (about
/// 44-50 bytes a state exact, 25 compact, and one BFS level of states) per
/// scenario searched at once; SPIN's compile (seconds) and searches (time and
/// memory of the same order in states); one nominal timed run a task and scenario
/// for the single points; the failure-set search, which is bounded like the
/// explorer's. Each worker thread works on its own copy of the job, O(job size).
/// The searches stop, never crash, at the memory and state bounds: then the
/// verdict is incomplete, never holds.
[[nodiscard]] VerifyReport verify_job(const Job& job, const VerifyOptions& options = {});

/// The job task a counterexample is about: the task of its last failure (a
/// recovery copy `T4.restore1.ask` counts for T4), else the first task its
/// message names, else the final task. O(events + message).
[[nodiscard]] TaskId counterexample_task(const Job& job, const Counterexample& c);

} // namespace hrcplan::verify
