// The explicit-state explorer over the pure core: breadth first over the states
// schedule() leaves, one environment move per transition, every property checked
// on the way. Nothing here re-implements the scheduler; it drives the core.
#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>
#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/explore.hpp>

#include <algorithm>
#include <chrono>
#include <deque>
#include <functional>
#include <unordered_map>
#include <unordered_set>

namespace hrcplan::verify {

const char* to_string(Property p) noexcept {
    switch (p) {
    case Property::needed: return "I1";
    case Property::recovery: return "I2";
    case Property::progress: return "I3";
    case Property::safety: return "I4";
    case Property::level_rule: return "I5";
    case Property::termination: return "I6";
    case Property::resilience: return "I7";
    }
    return "?";
}

const char* describe(Property p) noexcept {
    switch (p) {
    case Property::needed: return "no two equivalent paths active (a task starts only while needed)";
    case Property::recovery: return "recovery keeps the final task reachable";
    case Property::progress: return "progress: no deadlock";
    case Property::safety: return "safety: actors, resources, precedence, availability and levels";
    case Property::level_rule: return "the level rule";
    case Property::termination: return "termination";
    case Property::resilience: return "resilience: every run within the failure bound finishes";
    }
    return "?";
}

// Canonical, so that two histories reaching the same situation give one key: the
// core numbers recovery copies and choice points in the order failures happened,
// and keeps the choice points of formulas a recovery replaced. Nodes in scan order
// (copies by name before the task they serve), each with its data and the
// decisions of the choice points in its current formula, in prefix order.
std::string state_key(const State& s) {
    const detail::Graph& g = s.graph();
    std::string k;
    const std::size_t n = s.node_count();
    k.reserve(n * 8 + 64);
    auto put = [&](std::uint32_t v) { k.append(reinterpret_cast<const char*>(&v), sizeof v); };
    std::vector<NodeId> order(g.order.begin(), g.order.end());
    std::stable_sort(order.begin(), order.end(), [&](NodeId a, NodeId b) {
        NodeId sa = g.nodes[a].serves == no_node ? a : g.nodes[a].serves;
        NodeId sb = g.nodes[b].serves == no_node ? b : g.nodes[b].serves;
        if (sa != sb)
            return g.position[sa] < g.position[sb];
        bool ca = g.nodes[a].serves != no_node, cb = g.nodes[b].serves != no_node;
        if (ca != cb)
            return ca; // copies first
        return g.nodes[a].name < g.nodes[b].name;
    });
    put(static_cast<std::uint32_t>(n));
    for (NodeId x : order) {
        if (g.nodes[x].serves != no_node) {
            k += g.nodes[x].name;
            k += '\0';
        }
        const TaskRun& r = s.run(x);
        k += static_cast<char>(r.status);
        k += static_cast<char>(r.failures);
        k += static_cast<char>(r.restores);
        k += static_cast<char>(r.corrections);
        if (r.status == Status::running)
            put(r.actor);
        const std::uint32_t root = g.nodes[x].formula;
        const std::uint32_t size = FormulaView(&g.formulas[root]).size();
        for (std::uint32_t i = 0; i < size; ++i)
            if (g.formulas[root + i].kind() == FormulaNode::Kind::any)
                k += static_cast<char>(s.decision(g.choice_at[root + i]).alternative + 1);
    }
    const Scenario& sc = s.scenario();
    for (std::size_t a = 0; a < sc.present.size(); ++a) {
        k += static_cast<char>(sc.present[a]);
        k += static_cast<char>(sc.level[a]);
    }
    put(static_cast<std::uint32_t>(s.failures()));
    return k;
}

namespace {

using Clock = std::chrono::steady_clock;

std::string name(const State& s, NodeId x) { return std::string(node_name(s, x)); }

// failures and losses used so far: the core counts failures; a loss is an
// optional actor present at the start and absent now
int budget_used(const State& s, const Scenario& initial) {
    int lost = 0;
    for (std::size_t a = 0; a < initial.present.size(); ++a)
        lost += initial.present[a] && !s.scenario().present[a];
    return s.failures() + lost;
}

std::size_t done_count(const State& x) {
    std::size_t d = 0;
    for (NodeId y = 0; y < x.node_count(); ++y)
        d += x.status(y) == Status::done;
    return d;
}

} // namespace

bool handles_non_restorable(const State& s, NodeId x) {
    if (s.job().correct_block(origin(s, x)) != no_block)
        return true;
    // the job can still finish without x: every goal achievable with x failed
    const detail::Graph& g = s.graph();
    std::vector<bool> ach(s.node_count(), false);
    for (NodeId y : g.topo) {
        Status st = s.status(y);
        ach[y] = y != x && (st == Status::done ||
                            (st != Status::failed && admissible(s.job(), g.nodes[y].origin, s.scenario()) &&
                             evaluate(g.formula(y), [&](NodeId u) { return bool(ach[u]); })));
    }
    for (NodeId goal : goals(s))
        if (!ach[goal])
            return false;
    return true;
}

namespace {

// I1, I4, I5 for one start, on its exact pre-state
std::optional<std::pair<Property, std::string>> check_start(const State& pre, const Assignment& a) {
    const Job& job = pre.job();
    const NodeId t = a.task;
    const TaskId o = origin(pre, t);
    const Scenario& sc = pre.scenario();
    auto bad = [&](Property p, std::string why) { return std::make_optional(std::pair{p, name(pre, t) + " started on " + job.actor(a.actor).name + ": " + why}); };
    if (pre.status(t) != Status::pending)
        return bad(Property::safety, "it was " + std::string(to_string(pre.status(t))));
    if (!evaluate(pre.graph().formula(t), [&](NodeId u) { return pre.status(u) == Status::done; }))
        return bad(Property::safety, "its precedence did not hold");
    if (!sc.present[a.actor])
        return bad(Property::safety, "the actor is absent");
    if (pre.busy_with(a.actor) != no_node)
        return bad(Property::safety, "the actor was running " + name(pre, pre.busy_with(a.actor)));
    for (ResourceId r : job.resources(o))
        if (pre.holder(r) != no_node)
            return bad(Property::safety, std::string(job.resource_name(r)) + " was held by " + name(pre, pre.holder(r)));
    if (!can_take(job, o, a.actor, sc))
        return bad(Property::safety, "the actor cannot take it (kind or level)");
    std::vector<bool> needed = needed_tasks(pre);
    if (!needed[t])
        return bad(Property::needed, "it was not needed (discarded)");
    if (job.is_human_task(o)) {
        // the level rule, unless the scheduler's waiver applies (nothing running)
        bool something_runs = false;
        for (ActorId b = 0; b < job.actor_count(); ++b)
            something_runs = something_runs || pre.busy_with(b) != no_node;
        if (something_runs) {
            std::vector<bool> ach = achievable_tasks(pre);
            const int L = sc.level[a.actor];
            for (NodeId e : pre.graph().equivalents(t)) {
                int le = job.level(origin(pre, e));
                if (job.is_human_task(origin(pre, e)) && needed[e] && ach[e] && job.level(o) < le && le <= L)
                    return bad(Property::level_rule, "the equivalent " + name(pre, e) + " needs level " +
                                                         std::to_string(le) + ", which " + job.actor(a.actor).name +
                                                         " has (level " + std::to_string(L) + ")");
            }
            // across the team: no ready, higher-level equivalent that another free
            // human could take now under the paper's rule (SEMANTICS.md 4)
            for (NodeId e : pre.graph().equivalents(t)) {
                const TaskId eo = origin(pre, e);
                const int le = job.level(eo);
                if (!job.is_human_task(eo) || !needed[e] || !ach[e] || le <= job.level(o) ||
                    !evaluate(pre.graph().formula(e), [&](NodeId u) { return pre.status(u) == Status::done; }))
                    continue;
                bool free_resources = true;
                for (ResourceId r : job.resources(eo))
                    free_resources = free_resources && pre.holder(r) == no_node;
                if (!free_resources)
                    continue;
                for (ActorId b = 0; b < job.actor_count(); ++b) {
                    if (b == a.actor || job.actor(b).kind != ActorKind::human || pre.busy_with(b) != no_node ||
                        !can_take(job, eo, b, sc))
                        continue;
                    bool paper_rule = true;
                    for (NodeId f : pre.graph().equivalents(e)) {
                        const int lf = job.level(origin(pre, f));
                        paper_rule = paper_rule && !(job.is_human_task(origin(pre, f)) && needed[f] && ach[f] &&
                                                     le < lf && lf <= sc.level[b]);
                    }
                    if (paper_rule)
                        return bad(Property::level_rule, "the equivalent " + name(pre, e) + " (level " +
                                                             std::to_string(le) + ") could start on " +
                                                             job.actor(b).name + ", who suits it better");
                }
            }
        }
    }
    return std::nullopt;
}

struct Node {
    State state;
    std::uint32_t parent;
    std::uint32_t depth;
    std::optional<Event> event; ///< how it was reached
};

} // namespace

ExploreResult explore(const Job& job, const Scenario& s, const ExploreOptions& options) {
    auto t0 = Clock::now();
    ExploreResult result;
    result.scenario = s;
    StartOptions so;
    so.max_failures = options.max_failures;
    auto started = start(job, s, so);
    if (!started.ok()) {
        result.violation = Counterexample{Property::safety, started.error().message, s, {}};
        return result;
    }
    std::vector<Node> nodes;
    std::unordered_map<std::string, std::uint32_t> seen;
    std::deque<std::uint32_t> queue;
    auto path = [&](std::uint32_t i) {
        std::vector<Event> events;
        for (; nodes[i].event; i = nodes[i].parent)
            events.push_back(*nodes[i].event);
        std::reverse(events.begin(), events.end());
        return events;
    };
    auto violate = [&](Property p, std::string message, std::vector<Event> events) {
        if (!result.violation)
            result.violation = Counterexample{p, std::move(message), s, std::move(events)};
    };
    // schedule() step by step, checking every start; nullopt when a start broke a property
    // the events are built only for a counterexample, not on every transition
    using Events = std::function<std::vector<Event>()>;
    auto settle = [&](State st, const Events& events) -> std::optional<State> {
        while (auto step = schedule_step(st)) {
            for (const Assignment& a : step->assignments)
                if (auto bad = check_start(st, a)) {
                    violate(bad->first, bad->second, events());
                    return std::nullopt;
                }
            st = std::move(step->state);
        }
        return st;
    };
    auto add = [&](State st, std::uint32_t parent, std::uint32_t depth, std::optional<Event> ev) {
        std::string key = state_key(st);
        auto [it, fresh] = seen.emplace(std::move(key), static_cast<std::uint32_t>(nodes.size()));
        if (!fresh)
            return;
        nodes.push_back({std::move(st), parent, depth, std::move(ev)});
        queue.push_back(it->second);
        result.max_depth = std::max<std::size_t>(result.max_depth, depth);
    };
    {
        auto first = settle(started.value(), [] { return std::vector<Event>{}; });
        if (!first)
            return result;
        add(std::move(*first), 0, 0, std::nullopt);
    }
    while (!queue.empty() && !result.violation) {
        if (nodes.size() > options.max_states) {
            result.complete = false;
            break;
        }
        std::uint32_t i = queue.front();
        queue.pop_front();
        const State cur = nodes[i].state; // a copy: nodes may grow
        const std::uint32_t depth = nodes[i].depth;
        std::vector<NodeId> running;
        for (NodeId x = 0; x < cur.node_count(); ++x)
            if (cur.status(x) == Status::running)
                running.push_back(x);
        if (running.empty()) {
            if (finished(cur)) {
                ++result.finished;
                continue;
            }
            if (final_achievable(cur))
                violate(Property::progress,
                        "nothing runs and nothing can start, though the final task " +
                            std::string(job.id(job.final_task())) +
                            " is still achievable: " + blocked(cur).value_or("deadlock"),
                        path(i));
            else
                violate(Property::resilience, "the run ends blocked: " + blocked(cur).value_or("?"), path(i));
            break;
        }
        const bool budget = budget_used(cur, s) < options.max_failures;
        std::vector<Event> moves;
        for (NodeId x : running) {
            std::string n = name(cur, x);
            moves.push_back(Succeeded{n});
            if (!budget)
                continue;
            if (cur.run(x).failures < job.retries(origin(cur, x)))
                moves.push_back(Failed{n, FailureKind::restorable});
            if (handles_non_restorable(cur, x))
                moves.push_back(Failed{n, FailureKind::non_restorable});
        }
        if (budget && options.actor_loss)
            for (ActorId a = 0; a < job.actor_count(); ++a)
                if (job.actor(a).optional && cur.scenario().present[a])
                    moves.push_back(ActorLost{job.actor(a).name});
        const bool achievable_before = final_achievable(cur);
        const auto progress = std::pair(budget_used(cur, s), done_count(cur)); // I6's ranking before the move
        for (const Event& ev : moves) {
            ++result.transitions;
            auto next = observe(cur, ev);
            const Events events = [&] {
                auto e = path(i);
                e.push_back(ev);
                return e;
            };
            if (!next.ok()) {
                violate(Property::safety, "the core rejected a fitting event: " + next.error().message, events());
                break;
            }
            // I2: a failure the job's recovery paths cover keeps the final task achievable
            if (const auto* f = std::get_if<Failed>(&ev); f && achievable_before && !final_achievable(next.value())) {
                auto x = find_node(cur, f->task);
                TaskId o = origin(cur, *x);
                BlockId b = f->kind == FailureKind::restorable ? job.restore_block(o) : job.correct_block(o);
                bool covered = b != no_block;
                if (covered)
                    for (TaskId y = job.block(b).first; y < job.block(b).first + job.block(b).count; ++y)
                        covered = covered && admissible(job, y, next.value().scenario());
                if (covered) {
                    violate(Property::recovery,
                            "after " + describe(ev) + " the final task is no longer achievable, though the " +
                                std::string(to_string(job.block(b).kind)) + " path of " + std::string(job.id(o)) +
                                " is admissible: " + blocked(next.value()).value_or("?"),
                            events());
                    break;
                }
            }
            auto settled = settle(next.value(), events);
            if (!settled)
                break;
            // I6: (budget used, tasks done) grows with every move, and both are bounded
            if (std::pair(budget_used(*settled, s), done_count(*settled)) <= progress) {
                violate(Property::termination, "after " + describe(ev) + " the run made no progress: it may not end",
                        events());
                break;
            }
            add(std::move(*settled), i, depth + 1, ev);
        }
    }
    result.states = nodes.size();
    std::unordered_set<const void*> shared;
    for (const auto& n : nodes)
        result.memory_bytes += n.state.memory_bytes(shared);
    for (const auto& [k, v] : seen)
        result.memory_bytes += k.size() + sizeof(v) + 32;
    result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return result;
}

std::vector<SinglePoint> single_points_of_failure(const Job& job) {
    std::vector<SinglePoint> out;
    auto space = scenario_space(job, 4096);
    for (TaskId t = 0; t < job.top_level_count(); ++t)
        for (const Scenario& s : space) {
            auto nominal = simulate(job, s, {});
            if (!nominal.ok() || !nominal.value().summary.finished)
                continue; // infeasible scenarios are check's business
            SimulationScript script;
            script.failures[std::string(job.id(t))] = {FailureKind::non_restorable};
            auto sim = simulate(job, s, script);
            if (sim.ok() && !sim.value().summary.finished) {
                out.push_back({t, s, sim.value().summary.blocked});
                break;
            }
        }
    return out;
}

Replayed replay_events(const Job& job, const Scenario& s, const std::vector<Event>& events, int max_failures) {
    Replayed r;
    StartOptions so;
    so.max_failures = max_failures;
    auto st = start(job, s, so);
    if (!st.ok()) {
        r.fits = false;
        r.lines.push_back(st.error().message);
        return r;
    }
    auto started_text = [&](const Scheduled& sch) {
        std::string out;
        for (const auto& a : sch.assignments)
            out += (out.empty() ? "" : ", ") + std::string(node_name(sch.state, a.task)) + " on " +
                   job.actor(a.actor).name;
        return out.empty() ? std::string("-") : out;
    };
    Scheduled sch = schedule(st.value());
    r.lines.push_back("   0  (start)" + std::string(28, ' ') + started_text(sch));
    State cur = sch.state;
    for (std::size_t i = 0; i < events.size(); ++i) {
        auto next = observe(cur, events[i]);
        if (!next.ok()) {
            r.fits = false;
            r.lines.push_back("event " + describe(events[i]) + " does not fit: " + next.error().message);
            return r;
        }
        sch = schedule(next.value());
        std::string ev = describe(events[i]);
        std::string num = std::to_string(i + 1);
        r.lines.push_back(std::string(4 - std::min<std::size_t>(4, num.size()), ' ') + num + "  " + ev +
                          std::string(ev.size() < 35 ? 35 - ev.size() : 1, ' ') + started_text(sch));
        cur = sch.state;
    }
    r.finished = finished(cur);
    r.blocked = blocked(cur);
    return r;
}

} // namespace hrcplan::verify
