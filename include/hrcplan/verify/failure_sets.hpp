// Minimal failure sets (docs/semantics.md#14-minimal-failure-sets): for a scenario, the minimal
// multisets of at most K failures, of any kind and on any task, that can block the job: reliability
// engineering's minimal cut sets. Unlike I7's environment, every failure counts here: a restorable
// failure past a task's retries, a non-restorable failure of a task the job cannot do without, the
// loss of an optional actor.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/scenario.hpp>
#include <hrcplan/state.hpp>
#include <hrcplan/verify/explore.hpp>

#include <compare>
#include <string>
#include <vector>

namespace hrcplan::verify {

/// One failure: of a job task (a recovery copy counts as its template task,
/// `T4.restore.ask`), or the loss of an optional actor. A task without retries
/// has only the non-restorable atom: a restorable failure of it leads to the same
/// state.
struct FailureAtom {
    enum class Kind : std::uint8_t { restorable, non_restorable, loss };
    TaskId task = no_task;    ///< for failures
    ActorId actor = no_actor; ///< for losses
    Kind kind = Kind::restorable;
    /// By task (definition order), losses last, then by kind.
    friend auto operator<=>(const FailureAtom&, const FailureAtom&) = default;
};

/// `T4 restorable`, `T4 non_restorable`, `T5 fails` (a task without retries:
/// either kind of failure does the same), `R lost`.
[[nodiscard]] std::string describe(const Job& job, const FailureAtom& a);

struct FailureSet {
    std::vector<FailureAtom> atoms; ///< sorted; an atom may repeat (two restorable failures of T4)
    std::vector<Event> events; ///< a shortest run with exactly these failures that ends blocked
    std::string blocked;       ///< why it ends blocked
};

struct FailureSetsResult {
    Scenario scenario;
    std::vector<FailureSet> sets; ///< minimal ones, smallest first, then by atoms
    bool nominal_blocks = false;  ///< the run without failures already blocks (no sets are listed)
    bool complete = true; ///< false: the state bound stopped the search; more sets may exist
    std::size_t states = 0;
    double seconds = 0;
};

/// Breadth first over the runs of the core in `s` with at most options.max_failures
/// failures and losses of every kind, the multiset used so far part of the state;
/// the multisets of the runs that end blocked, reduced to the minimal ones. A run
/// whose multiset already holds a blocking one is not followed further (its
/// multisets cannot be minimal). options.max_states bounds the search.
[[nodiscard]] FailureSetsResult minimal_failure_sets(const Job& job, const Scenario& s,
                                                     const ExploreOptions& options = {});

} // namespace hrcplan::verify
