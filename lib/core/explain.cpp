// Explanations in the job's words, and the blocked verdict.
#include "transition.hpp"

#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>

#include <set>

namespace hrcplan {

namespace {

void print_node_formula(const detail::Graph& g, FormulaView f, bool inner, std::string& out) {
    switch (f.kind()) {
    case FormulaView::Kind::truth:
        out += "true";
        return;
    case FormulaView::Kind::ref:
        out += g.nodes[f.task()].name;
        return;
    case FormulaView::Kind::all:
    case FormulaView::Kind::any: {
        if (inner)
            out += '(';
        bool first = true;
        for (FormulaView op : f) {
            if (!first)
                out += f.kind() == FormulaView::Kind::all ? " & " : " | ";
            first = false;
            print_node_formula(g, op, true, out);
        }
        if (inner)
            out += ')';
        return;
    }
    }
}

std::string formula_text(const detail::Graph& g, FormulaView f, bool inner = false) {
    std::string out;
    print_node_formula(g, f, inner, out);
    return out;
}

std::string reason_for(const State& s, NodeId x) {
    const auto& g = detail::graph_of(s);
    std::string r = inadmissible_reason(s.job(), g.nodes[x].origin, s.scenario());
    std::string qualified = s.job().qualified_id(g.nodes[x].origin);
    if (r.compare(0, qualified.size(), qualified) == 0)
        r = g.nodes[x].name + r.substr(qualified.size());
    return r;
}

struct Blockers {
    const State& s;
    const std::vector<bool>& ach;
    std::vector<bool> visited;
    std::set<NodeId> failed, inadmissible;

    std::vector<NodeId> stack; ///< tasks to visit: the walk is iterative (deep chains)

    void task(NodeId first) {
        stack.push_back(first);
        while (!stack.empty()) {
            NodeId x = stack.back();
            stack.pop_back();
            if (visited[x])
                continue;
            visited[x] = true;
            if (s.status(x) == Status::failed) {
                failed.insert(x);
                continue;
            }
            if (!admissible(s.job(), detail::graph_of(s).nodes[x].origin, s.scenario())) {
                inadmissible.insert(x);
                continue;
            }
            formula(detail::graph_of(s).formula(x));
        }
    }
    // recursion over one formula only: the parser bounds a formula's depth
    void formula(FormulaView f) {
        auto ok = [&](FormulaView op) { return internal::achievable_under(op, ach); };
        switch (f.kind()) {
        case FormulaView::Kind::truth:
            return;
        case FormulaView::Kind::ref:
            if (!ach[f.task()])
                stack.push_back(f.task());
            return;
        case FormulaView::Kind::all:
        case FormulaView::Kind::any:
            for (FormulaView op : f)
                if (!ok(op))
                    formula(op);
            return;
        }
    }
};

std::string cause_text(const State& s, const Decision& d, const std::string& chosen) {
    const auto& g = detail::graph_of(s);
    switch (d.by) {
    case DecidedBy::start:
        return " when " + g.nodes[d.cause].name + " started";
    case DecidedBy::satisfied:
        if (chosen == "true") // no task to be done: it held from the start
            return ": it holds without any task";
        return " when " + chosen + " was done";
    case DecidedBy::reopened:
        return " when it was re-opened: the alternative it had could no longer be achieved";
    case DecidedBy::correction:
        return " to correct the failure of " + g.nodes[d.cause].name;
    case DecidedBy::none:
        break;
    }
    return "";
}

} // namespace

std::size_t choice_count(const State& s) {
    return detail::graph_of(s).choices.size();
}

std::string describe_choice(const State& s, std::size_t c) {
    const auto& g = detail::graph_of(s);
    const detail::ChoicePoint& cp = g.choices.at(c);
    if (cp.owner == no_node)
        return "a choice point that recovery rewrote";
    std::string text = "the choice " + formula_text(g, FormulaView(&g.formulas[cp.at])) + " of " +
                       g.nodes[cp.owner].name;
    const Decision& d = s.decision(c);
    if (d.alternative < 0)
        return text +
               (d.by == DecidedBy::reopened
                    ? " is open again: the alternative it was decided for can no longer be achieved"
                    : " is undecided");
    std::string chosen =
        formula_text(g, FormulaView(&g.formulas[cp.alternatives[d.alternative]]), true);
    return text + " is decided for " + chosen + cause_text(s, d, chosen);
}

std::optional<std::string> blocked(const State& s) {
    if (finished(s))
        return std::nullopt;
    const auto& g = detail::graph_of(s);
    if (!final_achievable(s)) {
        std::vector<bool> ach = achievable_tasks(s); // O(n): only to say why
        Blockers b{s, ach, std::vector<bool>(g.nodes.size(), false), {}, {}, {}};
        std::string what;
        for (NodeId goal : g.goals)
            if (!ach[goal]) {
                b.task(goal);
                what += (what.empty() ? "" : ", ") + g.nodes[goal].name;
            }
        std::string why;
        for (NodeId x : b.failed)
            why += (why.empty() ? "" : "; ") + g.nodes[x].name + " failed";
        for (NodeId x : b.inadmissible)
            why += (why.empty() ? "" : "; ") + reason_for(s, x);
        std::string subject =
            g.goals.size() == 1 && g.goals.front() == g.final
                ? "final task " + g.nodes[g.final].name
                : "the correction of final task " + g.nodes[g.final].name + " (" + what + ")";
        return subject + " cannot be reached" + (why.empty() ? "" : ": " + why);
    }
    // something runs: not stuck (every running task has its actor; O(actors))
    for (ActorId a = 0; a < s.job().actor_count(); ++a)
        if (s.busy_with(a) != no_node)
            return std::nullopt;
    if (schedule_step(s))
        return std::nullopt;
    return std::string(
        "nothing runs and nothing can start although the final task is achievable (deadlock)");
}

std::string explain(const State& s, NodeId x) {
    const auto& g = detail::graph_of(s);
    const Job& job = s.job();
    const std::string& name = g.nodes.at(x).name;
    TaskId o = g.nodes[x].origin;
    switch (s.status(x)) {
    case Status::done:
        return name + " is done";
    case Status::running:
        return name + " is running on " + job.actor(s.run(x).actor).name;
    case Status::failed: {
        NodeId fix = no_node;
        for (NodeId y = 0; y < g.nodes.size(); ++y)
            if (g.nodes[y].serves == x && g.nodes[y].kind == BlockKind::correct)
                fix = y;
        if (fix != no_node)
            return name + " failed; the correct path ending in " + g.nodes[fix].name +
                   " goes around it";
        return name + " failed and has no correct path";
    }
    case Status::pending:
        break;
    }
    auto need = [&](NodeId y) {
        return is_needed(s, y);
    }; // O(log n) each: explain runs per discard
    std::vector<bool> ach = achievable_tasks(s);
    if (!need(x) && !ach[x]) {
        Blockers b{s, ach, std::vector<bool>(g.nodes.size(), false), {}, {}, {}};
        b.task(x);
        std::string why;
        for (NodeId y : b.failed)
            why += (why.empty() ? "" : "; ") + g.nodes[y].name + " failed";
        for (NodeId y : b.inadmissible)
            why += (why.empty() ? "" : "; ") + reason_for(s, y);
        return name + " is discarded: it cannot be achieved" +
               (why.empty() ? "" : " (" + why + ")");
    }
    const std::string abandoned =
        s.run(x).abandons > 0 ? " (it was abandoned while it ran: it was no longer of use)" : "";
    if (!need(x)) {
        for (auto [c, i] : g.exclusive_in(x)) {
            const Decision& d = s.decision(c);
            if (d.alternative < 0 || static_cast<std::uint32_t>(d.alternative) == i)
                continue;
            const detail::ChoicePoint& cp = g.choices[c];
            const FormulaView alternative(&g.formulas[cp.alternatives[d.alternative]]);
            if (alternative.kind() == FormulaView::Kind::truth)
                return name + " is discarded: it is not needed: " + g.nodes[cp.owner].name +
                       "'s precedence " + formula_text(g, FormulaView(&g.formulas[cp.at])) +
                       " holds without it" + abandoned;
            std::string chosen = formula_text(g, alternative, true);
            return name + " is discarded: the choice " +
                   formula_text(g, FormulaView(&g.formulas[cp.at])) + " of " +
                   g.nodes[cp.owner].name + " was decided for " + chosen +
                   cause_text(s, d, chosen) + abandoned;
        }
        std::string users;
        for (NodeId d : g.dependents_of(x))
            if (s.status(d) != Status::pending)
                users += (users.empty() ? "" : ", ") + g.nodes[d].name + " (" +
                         std::string(to_string(s.status(d))) + ")";
        return name + " is discarded: no task still waiting needs it" +
               (users.empty() ? "" : "; its users: " + users) + abandoned;
    }
    if (auto a = startable(s, x))
        return name + " is startable on " + job.actor(*a).name;
    std::string waiting;
    for_each_ref(g.formula(x), [&](TaskId u) {
        if (s.status(u) != Status::done)
            waiting += (waiting.empty() ? "" : ", ") + g.nodes[u].name + " " +
                       std::string(to_string(s.status(u)));
    });
    if (!evaluate(g.formula(x), [&](TaskId u) { return s.status(u) == Status::done; }))
        return name + " waits for " + formula_text(g, g.formula(x)) + " (" + waiting + ")";
    for (ResourceId r : job.resources(o))
        if (NodeId h = s.holder(r); h != no_node)
            return name + " waits: " + std::string(job.resource_name(r)) + " is held by " +
                   g.nodes[h].name;
    if (!admissible(job, o, s.scenario()))
        return name + " waits: " + reason_for(s, x);
    std::string busy;
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        if (!can_take(job, o, a, s.scenario()))
            continue;
        if (NodeId b = s.busy_with(a); b != no_node) {
            busy +=
                (busy.empty() ? "" : ", ") + job.actor(a).name + " is busy with " + g.nodes[b].name;
            continue;
        }
        // free and able: the level rule holds it back
        if (job.actor(a).kind == ActorKind::human)
            if (auto e = internal::better_suited_for(s, x, a))
                return name + " waits: " + g.nodes[*e].name + " (level " +
                       std::to_string(job.level(g.nodes[*e].origin)) + ") suits operator " +
                       job.actor(a).name + " at level " + std::to_string(s.scenario().level[a]) +
                       " better";
        if (job.actor(a).kind == ActorKind::human)
            if (auto better = detail::better_suited_human(s, x, a))
                return name + " waits: its equivalent " + g.nodes[better->first].name + " (level " +
                       std::to_string(job.level(g.nodes[better->first].origin)) +
                       ") goes first to operator " + job.actor(better->second).name + " at level " +
                       std::to_string(s.scenario().level[better->second]) +
                       ", who suits it better than " + job.actor(a).name;
    }
    if (!busy.empty())
        return name + " waits: " + busy;
    return name + " waits";
}

} // namespace hrcplan
