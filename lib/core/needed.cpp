// Derived data of a state
// (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals): achievability, Needed
// and the discards it implies, the level rule (docs/semantics.md#7-startable-and-the-level-rule),
// and the choices decided by satisfaction
// (docs/semantics.md#4-when-a-choice-is-decided-and-re-opened).
// Kept incrementally by the transitions; refresh() derives it from scratch.
#include "transition.hpp"

#include <algorithm>
#include <queue>
#include <unordered_set>

namespace hrcplan::internal {

namespace {
bool done(const State& s, NodeId n) {
    return s.status(n) == Status::done;
}
} // namespace

bool holds_on_done(const State& s, FormulaView f) {
    return evaluate(f, [&](TaskId u) { return done(s, u); });
}

bool achievable_under(FormulaView f, const std::vector<bool>& ach) {
    return evaluate(f, [&](TaskId u) { return bool(ach[u]); });
}

std::vector<bool> compute_achievable(const State& s) {
    const auto& g = graph_of(s);
    std::vector<bool> ok(g.nodes.size(), false);
    for (NodeId x : g.topo) {
        Status st = s.status(x);
        // running: its actor is at it and the monitor decides how it ends; a
        // level drop below it does not take it away (semantics section 8)
        if (st == Status::done || st == Status::running)
            ok[x] = true;
        else if (st == Status::failed)
            ok[x] = false;
        else
            ok[x] = admissible(s.job(), g.nodes[x].origin, s.scenario()) &&
                    achievable_under(g.formula(x), ok);
    }
    return ok;
}

namespace {

// Needed (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals), with one
// decision of ours: an undecided `|` makes needed its achievable alternatives only (every
// one when none is), so that no work starts on a path the scenario cannot finish while
// another path can.
void mark_needed(const State& s, FormulaView f, const std::vector<bool>& ach,
                 std::vector<bool>& need, std::vector<NodeId>& stack) {
    switch (f.kind()) {
    case FormulaView::Kind::truth:
        return;
    case FormulaView::Kind::ref:
        if (s.status(f.task()) == Status::pending && !need[f.task()]) {
            need[f.task()] = true;
            stack.push_back(f.task());
        }
        return;
    case FormulaView::Kind::all:
        for (FormulaView op : f)
            mark_needed(s, op, ach, need, stack);
        return;
    case FormulaView::Kind::any:
        for_each_needed_alternative(s, f, ach, [&](FormulaView op) {
            mark_needed(s, op, ach, need, stack);
            return false;
        });
        return;
    }
}

std::vector<bool> compute_needed(const State& s, const std::vector<bool>& ach) {
    const auto& g = graph_of(s);
    std::vector<bool> need(g.nodes.size(), false);
    std::vector<NodeId> stack;
    for (NodeId goal : g.goals)
        if (s.status(goal) == Status::pending && !need[goal]) {
            need[goal] = true;
            stack.push_back(goal);
        }
    while (!stack.empty()) {
        NodeId d = stack.back();
        stack.pop_back();
        mark_needed(s, g.formula(d), ach, need, stack);
    }
    return need;
}

} // namespace

// Clause 1 of the level rule (paper Algorithm 2, with docs/semantics.md's
// departures): a needed, achievable human equivalent e that operator a can take,
// with level(x) < level(e) <= L (L: a's level now). The rule holds when none is.
std::optional<NodeId> better_suited_for(const State& s, NodeId x, ActorId a) {
    const auto& g = graph_of(s);
    const Job& job = s.job();
    const int level = s.scenario().level[a];
    int own = job.level(g.nodes[x].origin);
    for (NodeId e : g.equivalents(x)) {
        TaskId eo = g.nodes[e].origin;
        if (!job.is_human_task(eo) || !can_take(job, eo, a, s.scenario()) ||
            !Derived::needed(s, e) || !Derived::achievable(s)[e])
            continue;
        int el = job.level(eo);
        if (own < el && el <= level)
            return e;
    }
    return std::nullopt;
}

namespace {

bool level_rule(const State& s, NodeId x, ActorId a) {
    return !better_suited_for(s, x, a);
}

bool resources_free(const State& s, NodeId x) {
    for (ResourceId r : s.job().resources(graph_of(s).nodes[x].origin))
        if (s.holder(r) != no_node)
            return false;
    return true;
}

// The level rule across a team (docs/semantics.md#7-startable-and-the-level-rule): human a may not
// start x while a needed, achievable, ready equivalent e of a higher level could start now on
// another free human b that the paper's rule lets take it. With one human this
// never applies, and the rule is exactly Algorithm 2.
} // namespace

std::optional<std::pair<NodeId, ActorId>> better_suited(const State& s, NodeId x, ActorId a) {
    const auto& g = graph_of(s);
    const Job& job = s.job();
    int own = job.level(g.nodes[x].origin);
    for (NodeId e : g.equivalents(x)) {
        TaskId eo = g.nodes[e].origin;
        if (!job.is_human_task(eo) || job.level(eo) <= own || s.status(e) != Status::pending ||
            !Derived::needed(s, e) || !Derived::achievable(s)[e] ||
            !holds_on_done(s, g.formula(e)) || !resources_free(s, e))
            continue;
        for (ActorId b = 0; b < job.actor_count(); ++b)
            if (b != a && job.actor(b).kind == ActorKind::human && s.busy_with(b) == no_node &&
                can_take(job, eo, b, s.scenario()) && level_rule(s, e, b))
                return std::pair{e, b};
    }
    return std::nullopt;
}

std::optional<ActorId> pick_actor(const State& s, NodeId x, bool waive_level_rule) {
    const auto& g = graph_of(s);
    const Job& job = s.job();
    if (s.status(x) != Status::pending || !Derived::needed(s, x) || !holds_on_done(s, g.formula(x)))
        return std::nullopt;
    TaskId o = g.nodes[x].origin;
    for (ResourceId r : job.resources(o))
        if (s.holder(r) != no_node)
            return std::nullopt;
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        if (s.busy_with(a) != no_node || !can_take(job, o, a, s.scenario()))
            continue;
        if (!waive_level_rule && job.actor(a).kind == ActorKind::human &&
            (!level_rule(s, x, a) || better_suited(s, x, a)))
            continue;
        return a;
    }
    return std::nullopt;
}

// ------------------------------------------------------ derived data, kept

// Everything derived, from scratch: O(n). For the rare events.
void refresh(Transient& t) {
    const State& s = t.view();
    const auto& g = graph_of(s);
    std::vector<bool> ach = compute_achievable(s);
    std::vector<bool> need = compute_needed(s, ach);
    std::vector<NodeId> ready;
    for (NodeId x : g.order)
        if (s.status(x) == Status::pending && need[x] && holds_on_done(s, g.formula(x)))
            ready.push_back(x);
    t.achievable() = std::make_shared<const std::vector<bool>>(std::move(ach));
    std::vector<TaskRun> tasks = t.tasks().to_vector();
    for (NodeId x = 0; x < tasks.size(); ++x) {
        tasks[x].needed = need[x] ? 1 : 0;
        if (tasks[x].status == Status::pending && !need[x])
            t.candidate(x); // O(n) here anyway: every discarded task
    }
    t.tasks() = PersistentVector<TaskRun>(tasks);
    t.ready() = std::make_shared<const std::vector<NodeId>>(std::move(ready));
}

namespace {

// Does u stand where Needed propagates in f (under `&`, the chosen alternative,
// or an achievable alternative of an undecided `|`)?
bool in_needed_position(const State& s, FormulaView f, NodeId u) {
    switch (f.kind()) {
    case FormulaView::Kind::truth:
        return false;
    case FormulaView::Kind::ref:
        return f.task() == u;
    case FormulaView::Kind::all:
        for (FormulaView op : f)
            if (in_needed_position(s, op, u))
                return true;
        return false;
    case FormulaView::Kind::any:
        return for_each_needed_alternative(s, f, Derived::achievable(s), [&](FormulaView op) {
            return in_needed_position(s, op, u);
        });
    }
    return false;
}

bool is_goal(const detail::Graph& g, NodeId u) {
    return std::find(g.goals.begin(), g.goals.end(), u) != g.goals.end();
}

// A pending or running task is of use while it is a goal, or a pending needed
// task names it where Needed propagates.
bool has_needed_source(const State& s, NodeId u) {
    const auto& g = graph_of(s);
    if (is_goal(g, u))
        return true;
    for (NodeId d : g.dependents_of(u))
        if (s.status(d) == Status::pending && Derived::needed(s, d) &&
            in_needed_position(s, g.formula(d), u))
            return true;
    return false;
}

// A set of nodes that is usually tiny: a vector, and a hash set once it grows.
class NodeSet {
  public:
    bool insert(NodeId x) {
        if (big_.empty()) {
            if (std::find(small_.begin(), small_.end(), x) != small_.end())
                return false;
            small_.push_back(x);
            if (small_.size() > 32)
                big_.insert(small_.begin(), small_.end());
            return true;
        }
        return big_.insert(x).second;
    }
    [[nodiscard]] bool contains(NodeId x) const {
        return big_.empty() ? std::find(small_.begin(), small_.end(), x) != small_.end()
                            : big_.count(x) != 0;
    }
    [[nodiscard]] bool empty() const { return small_.empty(); }

  private:
    std::vector<NodeId> small_;
    std::unordered_set<NodeId> big_;
};

} // namespace

// Needed only shrinks on a start or a completion: re-check the candidates, and
// what they name, dependents before dependencies (decreasing topological rank), so
// that each task is looked at once with its dependents already settled.
void recheck(Transient& t, const std::vector<NodeId>& candidates) {
    const State& s = t.view();
    const auto& g = graph_of(s);
    std::priority_queue<std::pair<std::uint32_t, NodeId>> queue;
    NodeSet queued;
    auto push = [&](NodeId u) {
        if (s.status(u) == Status::pending && Derived::needed(s, u) && queued.insert(u))
            queue.emplace(g.rank[u], u);
    };
    for (NodeId u : candidates)
        push(u);
    NodeSet dropped;
    while (!queue.empty()) {
        NodeId u = queue.top().second;
        queue.pop();
        if (has_needed_source(s, u))
            continue;
        t.set_needed(u, false);
        t.candidate(u);
        dropped.insert(u);
        for_each_ref(g.formula(u), push);
    }
    if (dropped.empty())
        return;
    std::vector<NodeId> ready;
    for (NodeId x : Derived::ready(s))
        if (!dropped.contains(x))
            ready.push_back(x);
    t.ready() = std::make_shared<const std::vector<NodeId>>(std::move(ready));
}

// docs/semantics.md#10-abandoned-tasks: a running task of no more use is abandoned: its actor and
// resources are freed and it is pending (discarded) again. Running tasks
// propagate no Needed, so nothing else changes. O(actors x dependents).
void abandon_unused(Transient& t) {
    const State& s = t.view();
    for (bool stale = true; stale;) {
        stale = false;
        for (ActorId a = 0; a < s.job().actor_count(); ++a) {
            NodeId x = s.busy_with(a);
            if (x == no_node || has_needed_source(s, x))
                continue;
            release(t, x);
            TaskRun run = s.run(x);
            run.status = Status::pending;
            run.actor = no_actor;
            run.needed = 0;
            if (run.abandons < 255)
                ++run.abandons;
            t.tasks() = t.tasks().set(x, run);
            t.abandoned(Abandonment{x, a});
            t.candidate(x); // discarded now
            // A running task is achievable whatever its operator's level is now
            // (section 2); pending again, it is achievable only if admissible. When
            // its operator's level dropped below it, that changes: re-derive
            // (rare: a level drop, then the task was of no more use).
            stale = stale || !admissible(s.job(), graph_of(s).nodes[x].origin, s.scenario());
        }
        if (stale)
            refresh(t);
    }
}

// The refs of the alternatives of choice c other than i: what deciding c for i
// may discard.
void losers(const State& s, std::uint32_t c, std::int32_t i, std::vector<NodeId>& out) {
    const auto& cp = graph_of(s).choices[c];
    for (std::size_t j = 0; j < cp.alternatives.size(); ++j)
        if (static_cast<std::int32_t>(j) != i)
            for_each_ref(FormulaView(&graph_of(s).formulas[cp.alternatives[j]]),
                         [&](TaskId u) { out.push_back(u); });
}

void release(Transient& t, NodeId x) {
    const State& s = t.view();
    const Job& job = s.job();
    TaskRun run = s.run(x);
    if (run.actor != no_actor)
        t.actor_task()[run.actor] = no_node;
    for (ResourceId r : job.resources(graph_of(s).nodes[x].origin))
        if (s.holder(r) == x)
            t.holders() = t.holders().set(r, no_node);
}

// Choices decided by satisfaction, and re-opened when their alternative can no
// longer be achieved while another can, until nothing changes
// (docs/semantics.md#4-when-a-choice-is-decided-and-re-opened).
void normalize(Transient& t) {
    const State& s = t.view();
    const auto& g = graph_of(s);
    for (std::size_t round = 0; round <= g.choices.size(); ++round) {
        bool changed = false;
        std::vector<bool> ach = compute_achievable(s);
        for (std::uint32_t c = 0; c < g.choices.size(); ++c) {
            const detail::ChoicePoint& cp = g.choices[c];
            if (cp.owner == no_node || s.status(cp.owner) != Status::pending)
                continue;
            Decision d = s.decision(c);
            Decision next = d;
            if (d.alternative < 0) {
                for (std::size_t i = 0; i < cp.alternatives.size(); ++i)
                    if (holds_on_done(s, FormulaView(&g.formulas[cp.alternatives[i]]))) {
                        next =
                            Decision{static_cast<std::int32_t>(i), DecidedBy::satisfied, no_node};
                        break;
                    }
            } else if (!achievable_under(FormulaView(&g.formulas[cp.alternatives[d.alternative]]),
                                         ach)) {
                // re-opened: undecided again, so that the next start (by the level
                // rule) or completion decides it, not the formula's writing order
                for (std::size_t i = 0; i < cp.alternatives.size(); ++i)
                    if (achievable_under(FormulaView(&g.formulas[cp.alternatives[i]]), ach)) {
                        next = Decision{-1, DecidedBy::reopened, no_node};
                        break;
                    }
            }
            if (!(next == d)) {
                t.decisions() = t.decisions().set(c, next);
                changed = true;
            }
        }
        if (!changed)
            return;
    }
}

} // namespace hrcplan::internal
