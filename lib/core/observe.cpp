// observe(state, event): a monitor event, one named function per kind.
#include "transition.hpp"

namespace hrcplan {

using namespace internal;

namespace internal {

std::optional<NodeId> lookup(const State& s, std::string_view name) {
    if (auto t = s.job().find(name))
        return *t;
    auto it = graph_of(s).by_name.find(std::string(name));
    if (it == graph_of(s).by_name.end())
        return std::nullopt;
    return it->second;
}

Result<NodeId> running_task(const State& s, const std::string& name) {
    auto x = lookup(s, name);
    if (!x)
        return InputError{"unknown task '" + name + "'"};
    Status st = s.status(*x);
    if (st != Status::running)
        return InputError{name + " is not running: it is " + std::string(to_string(st))};
    return *x;
}

Result<ActorId> actor_named(const State& s, const std::string& name) {
    auto a = s.job().find_actor(name);
    if (!a)
        return InputError{"unknown actor '" + name + "'"};
    return *a;
}

} // namespace internal

namespace {

// Each kind of event, on the transient copy of the state. An error leaves the
// copy unused: the caller's state is the same value as before.
using Outcome = std::optional<InputError>;

/// The node of a completion or a failure: `name` looked up, or `resolved` when
/// the caller knows the node (observe_running).
Result<NodeId> running_target(const State& s, const std::string& name, NodeId resolved) {
    if (resolved == no_node)
        return running_task(s, name);
    if (resolved >= s.node_count())
        return InputError{"no task node " + std::to_string(resolved)};
    if (s.status(resolved) != Status::running)
        return InputError{std::string(node_name(s, resolved)) + " is not running: it is " +
                          std::string(to_string(s.status(resolved)))};
    return resolved;
}

/// `fast`: the derived data was kept up to date (a completion).
Outcome on_succeeded(Transient& t, const Succeeded& e, NodeId resolved, bool& fast) {
    const State& s = t.view();
    auto x = running_target(s, e.task, resolved);
    if (!x.ok())
        return x.error();
    release(t, x.value());
    TaskRun run = s.run(x.value());
    run.status = Status::done;
    run.actor = no_actor;
    t.tasks() = t.tasks().set(x.value(), run);
    // a running task is achievable, whatever its operator's level is now
    // (semantics section 8), so its completion keeps the derived data exact
    completed(t, x.value());
    fast = true;
    return std::nullopt;
}

Outcome on_failed(Transient& t, const Failed& e, NodeId resolved) {
    auto x = running_target(t.view(), e.task, resolved);
    if (!x.ok())
        return x.error();
    fail(t, x.value(), e.kind);
    return std::nullopt;
}

Outcome on_actor_lost(Transient& t, const ActorLost& e) {
    const State& s = t.view();
    auto a = actor_named(s, e.actor);
    if (!a.ok())
        return a.error();
    if (!s.scenario().present[a.value()])
        return InputError{e.actor + " is already absent"};
    t.scenario().present[a.value()] = false;
    if (NodeId x = s.busy_with(a.value()); x != no_node)
        fail(t, x, FailureKind::restorable, true);
    return std::nullopt;
}

Outcome on_actor_joined(Transient& t, const ActorJoined& e) {
    const State& s = t.view();
    auto a = actor_named(s, e.actor);
    if (!a.ok())
        return a.error();
    if (s.scenario().present[a.value()])
        return InputError{e.actor + " is already present"};
    t.scenario().present[a.value()] = true;
    return std::nullopt;
}

Outcome on_level_changed(Transient& t, const LevelChanged& e) {
    const State& s = t.view();
    auto a = actor_named(s, e.human);
    if (!a.ok())
        return a.error();
    const Actor& actor = s.job().actor(a.value());
    if (actor.kind != ActorKind::human)
        return InputError{e.human + " is a robot: only humans have levels"};
    if (e.level < actor.min_level || e.level > actor.max_level)
        return InputError{"level " + std::to_string(e.level) + " is outside " + e.human +
                          "'s levels " + std::to_string(actor.min_level) + ".." +
                          std::to_string(actor.max_level)};
    t.scenario().level[a.value()] = e.level;
    return std::nullopt;
}

Result<Observed> observe_impl(const State& in, const Event& event, NodeId resolved) {
    Transient t(in);
    bool fast = false;
    struct Dispatch {
        Transient& t;
        NodeId resolved;
        bool& fast;
        Outcome operator()(const Succeeded& e) const { return on_succeeded(t, e, resolved, fast); }
        Outcome operator()(const Failed& e) const { return on_failed(t, e, resolved); }
        Outcome operator()(const ActorLost& e) const { return on_actor_lost(t, e); }
        Outcome operator()(const ActorJoined& e) const { return on_actor_joined(t, e); }
        Outcome operator()(const LevelChanged& e) const { return on_level_changed(t, e); }
    };
    if (auto error = std::visit(Dispatch{t, resolved, fast}, event))
        return *error;
    if (!fast) { // failures, actors, levels: choices may re-open, achievability changes
        normalize(t);
        refresh(t);
        abandon_unused(t);
    }
    ++t.step();
    Effects effects = t.take_effects();
    return Observed{std::move(t).persistent(), std::move(effects)};
}

Result<State> state_of(Result<Observed> r) {
    if (!r.ok())
        return r.error();
    return std::move(r).value().state;
}

} // namespace

Result<State> observe(const State& in, const Event& event) {
    return state_of(observe_impl(in, event, no_node));
}

Result<Observed> observe_effects(const State& in, const Event& event) {
    return observe_impl(in, event, no_node);
}

Result<State> observe_running(const State& in, NodeId task, std::optional<FailureKind> failure) {
    if (failure)
        return state_of(observe_impl(in, Failed{std::string(), *failure}, task));
    return state_of(observe_impl(in, Succeeded{std::string()}, task));
}

} // namespace hrcplan
