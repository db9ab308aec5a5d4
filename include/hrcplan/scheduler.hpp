// The online scheduler (docs/semantics.md#8-the-transitions) as pure functions of an
// immutable State: start, schedule, observe, finished, explain. None of them
// mutates its argument; an event that does not fit the state is an error value
// and leaves nothing changed. Same job, scenario and events give the same
// decisions.
#pragma once

#include <hrcplan/state.hpp>

#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace hrcplan {

/// Why an input does not fit (an event, a scenario): in the job's words.
struct InputError {
    std::string message;
};

/// A value or an InputError.
template <class T> class Result {
  public:
    Result(T value) : v_(std::move(value)) {}
    Result(InputError e) : v_(std::move(e)) {}
    [[nodiscard]] bool ok() const noexcept { return v_.index() == 0; }
    [[nodiscard]] const T& value() const& { return std::get<0>(v_); }
    /// The value, moved out: by value, so that `for (auto& x : f().value())` is safe
    /// (a reference into the temporary Result would dangle).
    [[nodiscard]] T value() && { return std::get<0>(std::move(v_)); }
    [[nodiscard]] const InputError& error() const { return std::get<1>(v_); }

  private:
    std::variant<T, InputError> v_;
};

/// The state before anything ran. The scenario must fit the job's actors: only
/// optional actors absent, present humans' levels in their ranges. O(n + the
/// exclusive regions of the choice points).
[[nodiscard]] Result<State> start(const Job& job, const Scenario& scenario,
                                  StartOptions options = {});

/// What a transition did besides making the new state, for the cell to act on:
/// returned beside the state (as Scheduled returns its assignments), never kept
/// in it, so that a State is only the job's situation.
struct Effects {
    /// Tasks the transition may have discarded: a superset, in no order, of the
    /// tasks discarded now that were not before; check each with discarded(). Lets
    /// a driver report discards in O(what changed) instead of O(n) per event.
    std::vector<NodeId> discard_candidates;
    /// The running tasks it abandoned, in the order it did: the cell must stop
    /// them; their actors are free. In schedule(), `after_starts` says after how
    /// many of the assignments each happened.
    std::vector<Abandonment> abandoned;
    /// It stopped a recovery at the failure bound: without the bound, the failed
    /// task would have been restored and retried, or corrected.
    bool bound_stopped_recovery = false;
};

struct Scheduled {
    State state;
    std::vector<Assignment> assignments; ///< in the order they were made
    Effects effects;                     ///< what the starts discarded and abandoned
};

/// An event's transition: the new state and what it did.
struct Observed {
    State state;
    Effects effects;
};

/// Starts every startable task: repeatedly the first startable one in scan order
/// (definition order, recovery copies just before the task they serve),
/// re-deriving choices and Needed after each start (paper Algorithm 1, lines
/// 8-16), until none is left. When none is startable and nothing runs, the level
/// rule is waived for the first ready task an actor can take: level-rule waits
/// can form a cycle, and the rule must never stop the cell. O(ready tasks + what the start
/// discards) per start.
[[nodiscard]] Scheduled schedule(const State& state);

/// One start: the first startable task in scan order, or nothing. Repeating it
/// until nothing starts gives what schedule() gives (a start never makes an
/// earlier task startable). O(n).
[[nodiscard]] std::optional<Scheduled> schedule_step(const State& state);

/// Applies one monitor event. An unknown task or actor, a task that is not
/// running, a join of a present actor, a level outside the declared range: an
/// error naming why. O(n), plus the graph copy of a recovery.
[[nodiscard]] Result<State> observe(const State& state, const Event& event);
/// observe(), and what the transition did beside the new state (its discard
/// candidates, the running tasks it abandoned, a recovery the failure bound
/// stopped): what a cell driver reports. Same cost.
[[nodiscard]] Result<Observed> observe_effects(const State& state, const Event& event);
/// observe() of the completion (no failure) or the failure of running node `task`,
/// without looking its name up: for searches that already hold the node. The same
/// transition as observe(Succeeded/Failed{node_name(state, task)}).
[[nodiscard]] Result<State> observe_running(const State& state, NodeId task,
                                            std::optional<FailureKind> failure = std::nullopt);

/// The job is finished: the final task is done, or, when it failed and its
/// correct path went around it, every exit of that path is done.
[[nodiscard]] bool finished(const State& state);

/// Every goal (the final task, or the exits of its correction) is achievable.
[[nodiscard]] bool final_achievable(const State& state);

/// What finishes the job: the final task, or the exits of its correction.
[[nodiscard]] std::span<const NodeId> goals(const State& state);

/// Why the job cannot go on, when it cannot: the final task is not achievable
/// (with the tasks and rules that block it), or nothing runs and nothing can start.
[[nodiscard]] std::optional<std::string> blocked(const State& state);

/// Why a task is done, running, failed, discarded, waiting or startable, naming
/// the choice point, the rule and the tasks involved.
[[nodiscard]] std::string explain(const State& state, NodeId task);

/// `the choice T6 | T9 of T10 is decided for T6 when T3 started` (or `is undecided`).
[[nodiscard]] std::string describe_choice(const State& state, std::size_t choice);

/// Number of choice points of the state's graph.
[[nodiscard]] std::size_t choice_count(const State& state);

// ------------------------------------------------------------- derived views

/// docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals, derived from the
/// state: per node, needed.
[[nodiscard]] std::vector<bool> needed_tasks(const State& state);
/// One task's Needed: O(log n), where needed_tasks is O(n).
[[nodiscard]] bool is_needed(const State& state, NodeId task);
/// docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals: per node, achievable
/// (choices ignored).
[[nodiscard]] std::vector<bool> achievable_tasks(const State& state);
/// One task's achievability: O(1), where achievable_tasks copies all of them.
[[nodiscard]] bool is_achievable(const State& state, NodeId task);
/// Pending, needed, precedence met on the done set: the tasks schedule() looks at,
/// in scan order.
[[nodiscard]] const std::vector<NodeId>& ready_tasks(const State& state);
/// Pending and not needed.
[[nodiscard]] bool discarded(const State& state, NodeId task);
/// Would `schedule` start it now (with some actor)? The actor it would take.
[[nodiscard]] std::optional<ActorId> startable(const State& state, NodeId task);

[[nodiscard]] std::string_view node_name(const State& state, NodeId task);
[[nodiscard]] std::optional<NodeId> find_node(const State& state, std::string_view name);
/// The job task a node is (or copies).
[[nodiscard]] TaskId origin(const State& state, NodeId task);
/// The nodes in scan order.
[[nodiscard]] const std::vector<NodeId>& scan_order(const State& state);

} // namespace hrcplan
