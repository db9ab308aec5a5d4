// A reference implementation of Needed, achievability, exclusive sets, equivalent
// tasks and the level rule, written straight from
// docs/semantics.md#3-choice-points-cones-exclusive-sets-equivalent-tasks,
// docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals and
// docs/semantics.md#7-startable-and-the-level-rule,
// and slow on purpose (fixpoints over all tasks, full cones). The property tests
// compare the core with it at every step.
#pragma once

#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>

#include <algorithm>
#include <set>
#include <vector>

namespace hrcplan::reference {

using detail::Graph;

inline std::vector<bool> achievable(const State& s);

// Tasks "named under" a formula for Needed: under `&`, under the chosen
// alternative of a decided `|`, under every achievable alternative of an undecided
// one (every alternative when none is achievable: the project's decision,
// docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals).
inline void named_for_needed(const State& s, FormulaView f, const std::vector<bool>& ach,
                             std::set<NodeId>& out) {
    const Graph& g = hrcplan::detail::graph_of(s);
    switch (f.kind()) {
    case FormulaView::Kind::truth:
        return;
    case FormulaView::Kind::ref:
        out.insert(f.task());
        return;
    case FormulaView::Kind::all:
        for (FormulaView op : f)
            named_for_needed(s, op, ach, out);
        return;
    case FormulaView::Kind::any: {
        const Decision& d = s.decision(g.choice_at[g.offset(f)]);
        std::vector<FormulaView> ops(f.begin(), f.end());
        std::vector<bool> ok;
        for (FormulaView op : ops)
            ok.push_back(evaluate(op, [&](TaskId u) { return bool(ach[u]); }));
        bool none = std::find(ok.begin(), ok.end(), true) == ok.end();
        for (std::size_t i = 0; i < ops.size(); ++i)
            if (d.alternative == static_cast<int>(i) || (d.alternative < 0 && (none || ok[i])))
                named_for_needed(s, ops[i], ach, out);
        return;
    }
    }
}

/// The least set closed under the rules of Needed, by plain iteration
/// (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals).
inline std::vector<bool> needed(const State& s) {
    const Graph& g = hrcplan::detail::graph_of(s);
    std::vector<bool> need(g.nodes.size(), false);
    auto ach = achievable(s);
    if (s.status(g.final) == Status::pending)
        need[g.final] = true;
    for (bool changed = true; changed;) {
        changed = false;
        for (NodeId t = 0; t < g.nodes.size(); ++t) {
            if (!need[t] || s.status(t) != Status::pending)
                continue;
            std::set<NodeId> named;
            named_for_needed(s, g.formula(t), ach, named);
            for (NodeId u : named)
                if (s.status(u) == Status::pending && !need[u]) {
                    need[u] = true;
                    changed = true;
                }
        }
    }
    return need;
}

/// Achievable (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals), by
/// iteration to a fixpoint (no topological order).
inline std::vector<bool> achievable(const State& s) {
    const Graph& g = hrcplan::detail::graph_of(s);
    std::vector<bool> ach(g.nodes.size(), false);
    for (bool changed = true; changed;) {
        changed = false;
        for (NodeId t = 0; t < g.nodes.size(); ++t) {
            // running: achievable whatever its operator's level is now (section 8)
            bool v = s.status(t) == Status::done || s.status(t) == Status::running ||
                     (s.status(t) == Status::pending &&
                      admissible(s.job(), g.nodes[t].origin, s.scenario()) &&
                      evaluate(g.formula(t), [&](TaskId u) { return bool(ach[u]); }));
            if (v && !ach[t]) {
                ach[t] = true;
                changed = true;
            }
        }
    }
    return ach;
}

/// K(o,i): the tasks named in the alternative and all their ancestors.
inline std::set<NodeId> cone(const Graph& g, std::uint32_t alternative_root) {
    std::set<NodeId> out;
    std::vector<NodeId> stack;
    for_each_ref(FormulaView(&g.formulas[alternative_root]), [&](TaskId u) { stack.push_back(u); });
    while (!stack.empty()) {
        NodeId u = stack.back();
        stack.pop_back();
        if (!out.insert(u).second)
            continue;
        for_each_ref(g.formula(u), [&](TaskId w) { stack.push_back(w); });
    }
    return out;
}

struct Exclusive {
    std::vector<std::set<NodeId>> sets;    ///< E(o,i)
    std::vector<std::set<NodeId>> entries; ///< its entry tasks
};

inline Exclusive exclusive(const Graph& g, const detail::ChoicePoint& c) {
    Exclusive out;
    std::vector<std::set<NodeId>> cones;
    for (auto root : c.alternatives)
        cones.push_back(cone(g, root));
    for (std::size_t i = 0; i < cones.size(); ++i) {
        std::set<NodeId> e = cones[i];
        for (std::size_t j = 0; j < cones.size(); ++j)
            if (j != i)
                for (NodeId u : cones[j])
                    e.erase(u);
        std::set<NodeId> entries;
        for (NodeId x : e) {
            bool entry = true;
            for_each_ref(g.formula(x), [&](TaskId w) { entry = entry && !e.count(w); });
            if (entry)
                entries.insert(x);
        }
        out.sets.push_back(std::move(e));
        out.entries.push_back(std::move(entries));
    }
    return out;
}

/// The equivalent tasks of x: the entries of the other alternatives of every
/// choice point whose exclusive set holds x.
inline std::set<NodeId> equivalents(const Graph& g, NodeId x) {
    std::set<NodeId> out;
    for (const auto& c : g.choices) {
        if (c.owner == no_node)
            continue;
        Exclusive e = exclusive(g, c);
        for (std::size_t i = 0; i < e.sets.size(); ++i)
            if (e.sets[i].count(x))
                for (std::size_t j = 0; j < e.sets.size(); ++j)
                    if (j != i)
                        out.insert(e.entries[j].begin(), e.entries[j].end());
    }
    return out;
}

/// Paper Algorithm 2 with docs/semantics.md's departures: may human task x start
/// on operator a? Only equivalents that a can take (named for a or `any human`,
/// at a level a has now) count.
inline bool level_rule(const State& s, NodeId x, ActorId a) {
    const Graph& g = hrcplan::detail::graph_of(s);
    const Job& job = s.job();
    const int level = s.scenario().level[a];
    auto need = needed(s);
    auto ach = achievable(s);
    for (NodeId e : equivalents(g, x)) {
        TaskId eo = g.nodes[e].origin;
        if (job.is_human_task(eo) && can_take(job, eo, a, s.scenario()) && need[e] && ach[e] &&
            job.level(g.nodes[x].origin) < job.level(eo) && job.level(eo) <= level)
            return false;
    }
    return true;
}

} // namespace hrcplan::reference
