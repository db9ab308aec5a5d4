// The inside of the core's transitions (start, schedule, schedule_step, observe),
// shared by the files that implement them; not installed.
//
//   state.cpp      the value's own definitions and the public queries
//   needed.cpp     derived data: achievability, Needed, the level rule, choices
//   recovery.cpp   a failure: restore and retry, correct around, or fail
//   scheduler.cpp  start, schedule, schedule_step: who starts what
//   observe.cpp    observe: one named function per kind of event
//   graph.cpp      the adapted graph, and the graph surgery recovery uses
#pragma once

#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>

#include <memory>
#include <utility>
#include <vector>

namespace hrcplan::internal {

/// A state under construction: the only way the transitions change a State.
///
/// Like immer's `transient()`: a transition copies its argument into a Transient
/// (O(1) plus the per-actor vector: the persistent parts are shared), changes the
/// copy in place through the members below, and hands it back as a value with
/// `persistent()`. The argument is never touched, so every public transition is
/// a function `(state, event) -> state`. What the transition did beside the
/// state (discard candidates, abandonments, the failure bound) is collected in
/// its Effects, which `take_effects()` hands out: it is never part of the value.
class Transient {
  public:
    /// A transient copy of `from`, for one transition.
    explicit Transient(const State& from) : s_(from) {}
    /// An empty state, for start().
    Transient() = default;

    /// The state as it is now; reads see every change made so far.
    [[nodiscard]] const State& view() const noexcept { return s_; }
    /// The finished value. The Transient is spent.
    [[nodiscard]] State persistent() && { return std::move(s_); }
    /// What the transition did so far.
    [[nodiscard]] const Effects& effects() const noexcept { return effects_; }
    /// The effects, handed out once.
    [[nodiscard]] Effects take_effects() { return std::move(effects_); }

    Job& job() { return s_.job_; }
    std::shared_ptr<const detail::Graph>& graph() { return s_.graph_; }
    void set_scenario(Scenario sc) {
        s_.scenario_ = std::make_shared<const Scenario>(std::move(sc));
    }
    /// Copy on write: states share their scenario until one changes it.
    Scenario& scenario() {
        auto fresh = std::make_shared<Scenario>(*s_.scenario_);
        Scenario& ref = *fresh;
        s_.scenario_ = std::move(fresh);
        return ref;
    }
    PersistentVector<TaskRun>& tasks() { return s_.tasks_; }
    std::vector<NodeId>& actor_task() { return s_.actor_task_; }
    PersistentVector<NodeId>& holders() { return s_.resource_holder_; }
    PersistentVector<Decision>& decisions() { return s_.decisions_; }
    int& failures() { return s_.failures_; }
    int& loss_failures() { return s_.loss_failures_; }
    void bound_stopped() { effects_.bound_stopped_recovery = true; }
    StartOptions& options() { return s_.options_; }
    std::uint64_t& step() { return s_.step_; }
    std::shared_ptr<const std::vector<bool>>& achievable() { return s_.achievable_; }
    void set_needed(NodeId x, bool v) {
        TaskRun r = s_.tasks_[x];
        r.needed = v ? 1 : 0;
        s_.tasks_ = s_.tasks_.set(x, r);
    }
    std::shared_ptr<const std::vector<NodeId>>& ready() { return s_.ready_; }
    /// The abandonments from index `from` on happened after `starts` starts.
    void stamp_abandoned(std::size_t from, std::size_t starts) {
        for (std::size_t i = from; i < effects_.abandoned.size(); ++i)
            effects_.abandoned[i].after_starts = static_cast<std::uint32_t>(starts);
    }
    void abandoned(Abandonment a) { effects_.abandoned.push_back(a); }
    /// x may have been discarded by this transition.
    void candidate(NodeId x) { effects_.discard_candidates.push_back(x); }

  private:
    State s_;
    Effects effects_;
};

/// Read access to a state's derived data (kept by the transitions, never compared).
struct Derived {
    static const std::vector<bool>& achievable(const State& s) { return *s.achievable_; }
    static bool needed(const State& s, NodeId x) { return s.tasks_[x].needed != 0; }
    static const std::vector<NodeId>& ready(const State& s) { return *s.ready_; }
};

// ------------------------------------------------- shared by the transitions

inline const detail::Graph& graph_of(const State& s) {
    return detail::graph_of(s);
}

/// f holds when exactly the done tasks are true.
bool holds_on_done(const State& s, FormulaView f);
/// f holds when the achievable tasks are true: `evaluate(f, achievable)`, the one
/// way the core asks whether a formula (an alternative) can still be satisfied.
bool achievable_under(FormulaView f, const std::vector<bool>& ach);
/// Achievability from scratch
/// (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals): O(n + formula
/// sizes).
std::vector<bool> compute_achievable(const State& s);

/// The operands of the choice at `any` (an `|` formula) that carry Needed
/// (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals, with our decision):
/// the decided alternative; when undecided, every achievable alternative, or every alternative when
/// none is. `fn(op)` returns true to stop early; returns whether it stopped.
template <class Fn>
bool for_each_needed_alternative(const State& s, FormulaView any, const std::vector<bool>& ach,
                                 Fn fn) {
    const detail::Graph& g = graph_of(s);
    const Decision& d = s.decision(g.choice_at[g.offset(any)]);
    bool some_achievable = false;
    if (d.alternative < 0)
        for (FormulaView op : any)
            some_achievable = some_achievable || achievable_under(op, ach);
    std::int32_t i = 0;
    for (FormulaView op : any) {
        if (d.alternative == i ||
            (d.alternative < 0 && (!some_achievable || achievable_under(op, ach))))
            if (fn(op))
                return true;
        ++i;
    }
    return false;
}

/// An actor who may start x now (free, able, resources free, the level rule),
/// the level rule waived when `waive_level_rule`.
std::optional<ActorId> pick_actor(const State& s, NodeId x, bool waive_level_rule = false);
/// Clause 1 of the level rule: an equivalent of x that suits operator a better
/// (a can take it, it is needed and achievable, its level is above x's and at
/// most a's). The rule lets a start x when there is none.
std::optional<NodeId> better_suited_for(const State& s, NodeId x, ActorId a);
/// The level rule across a team: a better-suited equivalent and its human.
std::optional<std::pair<NodeId, ActorId>> better_suited(const State& s, NodeId x, ActorId a);

/// Every derived datum from scratch: O(n). For the rare events.
void refresh(Transient& t);
/// Needed only shrinks on a start or a completion: re-check the candidates.
void recheck(Transient& t, const std::vector<NodeId>& candidates);
/// Abandons the running tasks of no more use (docs/semantics.md#10-abandoned-tasks).
void abandon_unused(Transient& t);
/// The refs of the alternatives of choice c other than i.
void losers(const State& s, std::uint32_t c, std::int32_t i, std::vector<NodeId>& out);
/// Frees x's actor and resources.
void release(Transient& t, NodeId x);
/// Choices decided by satisfaction, or re-opened, until nothing changes.
void normalize(Transient& t);

/// x is done: its dependents may become ready, choices they own may be satisfied.
void completed(Transient& t, NodeId x);

/// A failure of running x (docs/semantics.md#9-recovery): restore and retry, correct around, or
/// fail. `lost`: its actor left (restored and retried even with no retries left).
void fail(Transient& t, NodeId x, FailureKind kind, bool lost = false);

/// The task node of a name (a task id or a recovery copy's name).
std::optional<NodeId> lookup(const State& s, std::string_view name);
/// The next start: the first startable task in scan order, the level rule
/// waived when nothing runs and nothing could start otherwise.
std::optional<Assignment> next_start(const State& s);

} // namespace hrcplan::internal
