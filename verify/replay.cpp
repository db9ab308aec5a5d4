// Two checkers of an alternative schedule: directly through the core's
// definitions, and by Z3 over the trace as fixed facts. They share only the
// wording of the messages and the choice points' private alternatives; each
// decides on its own which rules break. Times are compared in thousandths, as in
// the Z3 schedule encoding.
#include <hrcplan/detail/graph.hpp>
#include <hrcplan/print.hpp>
#include <hrcplan/verify/replay.hpp>

#include <z3++.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>

namespace hrcplan::verify {

const char* to_string(Rule r) noexcept {
    switch (r) {
    case Rule::duration:
        return "duration";
    case Rule::absent_actor:
        return "absent-actor";
    case Rule::wrong_actor:
        return "wrong-actor";
    case Rule::level:
        return "level";
    case Rule::precedence:
        return "precedence";
    case Rule::actor_busy:
        return "actor-busy";
    case Rule::resource_busy:
        return "resource-busy";
    case Rule::alternatives:
        return "alternatives";
    case Rule::unneeded:
        return "unneeded";
    case Rule::final_missing:
        return "final-missing";
    }
    return "?";
}

bool operator<(const Violation& a, const Violation& b) {
    return std::tie(a.time, a.rule, a.tasks, a.message) <
           std::tie(b.time, b.rule, b.tasks, b.message);
}

std::vector<ChoiceAlternatives> choice_alternatives(const Job& job) {
    detail::Graph g = detail::initial_graph(job);
    std::vector<ChoiceAlternatives> out;
    for (const detail::ChoicePoint& c : g.choices) {
        ChoiceAlternatives p;
        p.owner = c.owner;
        p.choice = print_formula(job, FormulaView(&g.formulas[c.at]));
        for (std::size_t i = 0; i < c.alternatives.size(); ++i) {
            p.alternative.push_back(
                print_formula(job, FormulaView(&g.formulas[c.alternatives[i]])));
            p.tasks.emplace_back(c.exclusive[i].begin(), c.exclusive[i].end());
        }
        out.push_back(std::move(p));
    }
    return out;
}

namespace {

using Ms = std::int64_t;
Ms ms(double t) {
    return std::llround(t * 1000);
}
constexpr double never = std::numeric_limits<double>::infinity();

std::string num(Ms v) {
    std::ostringstream o;
    o << static_cast<double>(v) / 1000;
    return o.str();
}

// The trace by task: index in the trace or -1; times in thousandths.
struct Facts {
    std::vector<int> at;
    std::vector<Ms> start, end;
    std::vector<ActorId> actor;
    std::vector<char> abandoned;

    Facts(const Job& job, const std::vector<TraceEntry>& trace) {
        const std::size_t n = job.top_level_count();
        at.assign(n, -1);
        abandoned.assign(n, 0);
        start.assign(n, 0);
        end.assign(n, 0);
        actor.assign(n, 0);
        for (std::size_t k = 0; k < trace.size(); ++k) {
            TaskId t = trace[k].task;
            at[t] = static_cast<int>(k);
            start[t] = ms(trace[k].start);
            end[t] = ms(trace[k].end);
            actor[t] = trace[k].actor;
            abandoned[t] = trace[k].abandoned;
        }
    }
    /// ran to its end and succeeded
    bool done(TaskId t) const { return at[t] >= 0 && !abandoned[t]; }
    /// in the trace: done, or abandoned
    bool ran(TaskId t) const { return at[t] >= 0; }
    // the pair (later, earlier) by (start, id)
    std::vector<TaskId> pair(TaskId t, TaskId u) const {
        return std::tie(start[t], t) > std::tie(start[u], u) ? std::vector{t, u}
                                                             : std::vector{u, t};
    }
    double later_start(TaskId t, TaskId u) const {
        return static_cast<double>(std::max(start[t], start[u])) / 1000;
    }
};

// ---- the wording, shared by both checkers
struct Words {
    const Job& job;
    const Scenario& s;
    const Facts& f;

    std::string id(TaskId t) const { return std::string(job.id(t)); }
    std::string actor(ActorId a) const { return job.actor(a).name; }
    double time(TaskId t) const { return static_cast<double>(f.start[t]) / 1000; }
    std::string span(TaskId t) const { return num(f.start[t]) + "-" + num(f.end[t]); }

    Violation duration(TaskId t) const {
        return {Rule::duration,
                time(t),
                {t},
                id(t) + " runs from " + num(f.start[t]) + " to " + num(f.end[t]) +
                    ", but it takes " + num(ms(job.duration(t)))};
    }
    Violation absent(TaskId t) const {
        return {Rule::absent_actor,
                time(t),
                {t},
                id(t) + " runs on " + actor(f.actor[t]) + " at " + num(f.start[t]) + ", but " +
                    actor(f.actor[t]) + " is absent in the scenario"};
    }
    Violation wrong(TaskId t) const {
        return {Rule::wrong_actor,
                time(t),
                {t},
                id(t) + " runs on " + actor(f.actor[t]) + " at " + num(f.start[t]) +
                    ", but it is for " + job.who_text(t)};
    }
    Violation level(TaskId t) const {
        ActorId a = f.actor[t];
        return {Rule::level,
                time(t),
                {t},
                id(t) + " runs on " + actor(a) + " at " + num(f.start[t]) +
                    ", but it needs level " + std::to_string(job.level(t)) + " and " + actor(a) +
                    " works at level " + std::to_string(s.level[a])};
    }
    Violation precedence(TaskId t) const {
        std::vector<std::string> unmet;
        for_each_ref(job.precedence(t), [&](TaskId u) {
            std::string w = !f.done(u)              ? id(u) + " is never done"
                            : f.end[u] > f.start[t] ? id(u) + " ends at " + num(f.end[u])
                                                    : std::string();
            if (!w.empty() && std::find(unmet.begin(), unmet.end(), w) == unmet.end())
                unmet.push_back(w);
        });
        std::string msg = id(t) + " starts at " + num(f.start[t]) + ", before its precedence " +
                          print_formula(job, job.precedence(t)) + " holds";
        for (std::size_t i = 0; i < unmet.size(); ++i)
            msg += (i ? "; " : ": ") + unmet[i];
        return {Rule::precedence, time(t), {t}, msg};
    }
    Violation actor_busy(TaskId t, TaskId u) const {
        auto p = f.pair(t, u);
        return {Rule::actor_busy, f.later_start(t, u), p,
                actor(f.actor[t]) + " runs " + id(p[0]) + " (" + span(p[0]) + ") while it runs " +
                    id(p[1]) + " (" + span(p[1]) + "): one task at a time"};
    }
    Violation resource_busy(TaskId t, TaskId u, ResourceId r) const {
        auto p = f.pair(t, u);
        return {Rule::resource_busy, f.later_start(t, u), p,
                std::string(job.resource_name(r)) + " is held by " + id(p[0]) + " (" + span(p[0]) +
                    ") and by " + id(p[1]) + " (" + span(p[1]) + ") at once"};
    }
    // alternative j of c was worked on beside another one, and the schedule is
    // still one without it (the others at their times): it breaks when the later
    // of the two was first worked on
    Violation alternatives(const ChoiceAlternatives& c, std::size_t j) const {
        auto earliest = [&](const std::vector<TaskId>& set) {
            TaskId best = no_task;
            for (TaskId u : set)
                if (f.done(u) &&
                    (best == no_task || std::tie(f.start[u], u) < std::tie(f.start[best], best)))
                    best = u;
            return best;
        };
        TaskId mine = earliest(c.tasks[j]), other = no_task;
        for (std::size_t i = 0; i < c.tasks.size(); ++i)
            if (i != j) {
                TaskId e = earliest(c.tasks[i]);
                if (e != no_task &&
                    (other == no_task || std::tie(f.start[e], e) < std::tie(f.start[other], other)))
                    other = e;
            }
        std::vector<std::string> wasted;
        for (TaskId u : c.tasks[j])
            if (f.done(u))
                wasted.push_back(id(u));
        std::string list;
        for (std::size_t k = 0; k < wasted.size(); ++k)
            list += (k ? ", " : "") + wasted[k];
        return {Rule::alternatives,
                static_cast<double>(std::max(f.start[mine], f.start[other])) / 1000,
                {mine, other},
                list + " (alternative " + c.alternative[j] + " of the choice " + c.choice + " of " +
                    id(c.owner) + ") worked on beside " + id(other) +
                    " (another alternative), though the schedule, every other task at its "
                    "times, is complete without " +
                    (wasted.size() == 1 ? "it" : "them") + ": two equivalent paths"};
    }
    Violation unneeded(TaskId t) const {
        return {Rule::unneeded,
                time(t),
                {t},
                id(t) + " runs on " + actor(f.actor[t]) + " from " + span(t) +
                    ", but no route from the final task " + id(job.final_task()) +
                    " needs it: work for nothing"};
    }
    // t ends after the final task starts: nothing the final task waited for
    Violation too_late(TaskId t) const {
        TaskId fin = job.final_task();
        return {Rule::unneeded,
                time(t),
                {t},
                id(t) + " runs on " + actor(f.actor[t]) + " from " + span(t) +
                    ", but the final task " + id(fin) + " starts at " + num(f.start[fin]) +
                    ": nothing needs work that ends after it, so this is work for nothing"};
    }
    Violation final_missing() const {
        TaskId fin = job.final_task();
        return {Rule::final_missing, never, {fin}, "the final task " + id(fin) + " is never done"};
    }
};

bool uses(const Job& job, TaskId u, ResourceId r) {
    auto ru = job.resources(u);
    return std::find(ru.begin(), ru.end(), r) != ru.end();
}

bool allowed(const Job& job, TaskId t, ActorId a) {
    Who w = job.who(t);
    switch (w.kind) {
    case Who::Kind::actor:
        return w.actor == a;
    case Who::Kind::any_human:
        return job.actor(a).kind == ActorKind::human;
    case Who::Kind::any_robot:
        return job.actor(a).kind == ActorKind::robot;
    }
    return false;
}

bool is_human(const Job& job, ActorId a) {
    return job.actor(a).kind == ActorKind::human;
}

} // namespace

TraceVerdict check_trace(const Job& job, const Scenario& s, const std::vector<TraceEntry>& trace) {
    Facts f(job, trace);
    Words w{job, s, f};
    TraceVerdict v;
    auto& out = v.violations;
    for (const TraceEntry& e : trace) {
        TaskId t = e.task;
        ActorId a = e.actor;
        if (e.abandoned ? f.end[t] - f.start[t] > ms(job.duration(t))
                        : f.end[t] - f.start[t] != ms(job.duration(t)))
            out.push_back(w.duration(t));
        if (!s.present[a])
            out.push_back(w.absent(t));
        if (!allowed(job, t, a))
            out.push_back(w.wrong(t));
        if (is_human(job, a) && s.level[a] < job.level(t))
            out.push_back(w.level(t));
        if (!evaluate(job.precedence(t),
                      [&](TaskId u) { return f.done(u) && f.end[u] <= f.start[t]; }))
            out.push_back(w.precedence(t));
    }
    for (std::size_t i = 0; i < trace.size(); ++i)
        for (std::size_t j = i + 1; j < trace.size(); ++j) {
            TaskId t = trace[i].task, u = trace[j].task;
            bool overlap = f.start[t] < f.end[u] && f.start[u] < f.end[t];
            if (!overlap)
                continue;
            if (f.actor[t] == f.actor[u])
                out.push_back(w.actor_busy(t, u));
            for (ResourceId r : job.resources(t))
                if (uses(job, u, r))
                    out.push_back(w.resource_busy(t, u, r));
        }
    for (const auto& c : choice_alternatives(job)) {
        auto used = [&](std::size_t i) {
            return std::any_of(c.tasks[i].begin(), c.tasks[i].end(),
                               [&](TaskId u) { return f.done(u); });
        };
        for (std::size_t j = 0; j < c.tasks.size(); ++j) {
            bool another = false;
            for (std::size_t i = 0; i < c.tasks.size(); ++i)
                another = another || (i != j && used(i));
            if (!another || !used(j))
                continue;
            // the trace without alternative j's tasks, every other task at its own
            // times: still a schedule (each kept task's precedence holds when it
            // starts on the kept tasks ended by then) that does the final task?
            auto kept = [&](TaskId u) {
                return f.done(u) && !std::binary_search(c.tasks[j].begin(), c.tasks[j].end(), u);
            };
            bool plan = kept(job.final_task());
            for (TaskId t = 0; t < job.top_level_count() && plan; ++t)
                if (kept(t) && !evaluate(job.precedence(t), [&](TaskId u) {
                        return kept(u) && f.end[u] <= f.start[t];
                    }))
                    plan = false;
            if (plan)
                out.push_back(w.alternatives(c, j));
        }
    }
    // unneeded: the tasks some route from the final task names, walked back
    std::vector<char> route(job.top_level_count(), 0);
    std::vector<TaskId> stack{job.final_task()};
    route[job.final_task()] = 1;
    while (!stack.empty()) {
        TaskId t = stack.back();
        stack.pop_back();
        for_each_ref(job.precedence(t), [&](TaskId u) {
            if (!route[u]) {
                route[u] = 1;
                stack.push_back(u);
            }
        });
    }
    for (const TraceEntry& e : trace)
        if (!route[e.task])
            out.push_back(w.unneeded(e.task));
        else if (e.task != job.final_task() && f.ran(job.final_task()) &&
                 f.end[e.task] > f.start[job.final_task()])
            out.push_back(w.too_late(e.task));
    if (!f.done(job.final_task()))
        out.push_back(w.final_missing());
    std::sort(out.begin(), out.end());
    return v;
}

TraceVerdict z3_check_trace(const Job& job, const Scenario& s, const std::vector<TraceEntry>& trace,
                            bool smt2) {
    Facts f(job, trace);
    Words w{job, s, f};
    z3::context c;
    const std::size_t n = job.top_level_count();
    std::vector<z3::expr> x, st, en, act, present, level;
    for (TaskId t = 0; t < n; ++t) {
        std::string id(job.id(t));
        x.push_back(c.bool_const(("x_" + id).c_str()));
        st.push_back(c.int_const(("s_" + id).c_str()));
        en.push_back(c.int_const(("e_" + id).c_str()));
        act.push_back(c.int_const(("actor_" + id).c_str()));
    }
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        present.push_back(c.bool_const(("present_" + job.actor(a).name).c_str()));
        level.push_back(c.int_const(("level_" + job.actor(a).name).c_str()));
    }
    // ---- the facts: the trace and the scenario, hard
    z3::expr_vector facts(c);
    std::vector<z3::expr> ab; // abandoned: in the trace, holding actor and resources, not done
    for (TaskId t = 0; t < n; ++t)
        ab.push_back(c.bool_const(("abandoned_" + std::string(job.id(t))).c_str()));
    for (TaskId t = 0; t < n; ++t) {
        facts.push_back(f.done(t) ? x[t] : !x[t]);
        facts.push_back(f.ran(t) && f.abandoned[t] ? ab[t] : !ab[t]);
        if (f.ran(t)) {
            facts.push_back(st[t] == c.int_val(f.start[t]));
            facts.push_back(en[t] == c.int_val(f.end[t]));
            facts.push_back(act[t] == c.int_val(static_cast<int>(f.actor[t])));
        }
    }
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        facts.push_back(s.present[a] ? present[a] : !present[a]);
        facts.push_back(level[a] == c.int_val(s.level[a]));
    }
    // ---- the rules, tracked, each with the violation it stands for
    std::vector<std::pair<z3::expr, Violation>> rules;
    auto rule = [&](z3::expr e, Violation v) { rules.emplace_back(std::move(e), std::move(v)); };
    auto is = [&](TaskId t, ActorId a) { return act[t] == c.int_val(static_cast<int>(a)); };
    auto disjoint = [&](TaskId t, TaskId u) { return en[t] <= st[u] || en[u] <= st[t]; };
    std::vector<TaskId> in_trace;
    for (const TraceEntry& e : trace)
        in_trace.push_back(e.task);
    // encode_durations
    for (TaskId t : in_trace)
        rule(z3::implies(x[t], en[t] - st[t] == c.int_val(ms(job.duration(t)))) &&
                 z3::implies(ab[t], en[t] - st[t] <= c.int_val(ms(job.duration(t)))),
             w.duration(t));
    auto ran = [&](TaskId t) { return x[t] || ab[t]; };
    // encode_availability, encode_actors (who may take it), encode_levels
    for (TaskId t : in_trace) {
        z3::expr_vector here(c), mine(c), levels(c);
        for (ActorId a = 0; a < job.actor_count(); ++a) {
            here.push_back(z3::implies(is(t, a), present[a]));
            if (allowed(job, t, a))
                mine.push_back(is(t, a));
            if (is_human(job, a))
                levels.push_back(z3::implies(is(t, a), level[a] >= c.int_val(job.level(t))));
        }
        rule(z3::implies(ran(t), z3::mk_and(here)), w.absent(t));
        rule(z3::implies(ran(t), z3::mk_or(mine)), w.wrong(t));
        rule(z3::implies(ran(t), z3::mk_and(levels)), w.level(t));
    }
    // encode_precedence: a ref u reads as (x_u and e_u <= s_t)
    std::function<z3::expr(FormulaView, TaskId)> formula = [&](FormulaView g,
                                                               TaskId t) -> z3::expr {
        switch (g.kind()) {
        case FormulaView::Kind::truth:
            return c.bool_val(true);
        case FormulaView::Kind::ref:
            return x[g.task()] && en[g.task()] <= st[t];
        case FormulaView::Kind::all:
        case FormulaView::Kind::any: {
            z3::expr_vector ops(c);
            for (FormulaView op : g)
                ops.push_back(formula(op, t));
            return g.kind() == FormulaView::Kind::all ? z3::mk_and(ops) : z3::mk_or(ops);
        }
        }
        return c.bool_val(true);
    };
    for (TaskId t : in_trace)
        rule(z3::implies(ran(t), formula(job.precedence(t), t)), w.precedence(t));
    // encode_actors (one at a time), encode_resources
    for (std::size_t i = 0; i < in_trace.size(); ++i)
        for (std::size_t j = i + 1; j < in_trace.size(); ++j) {
            TaskId t = in_trace[i], u = in_trace[j];
            rule(z3::implies(ran(t) && ran(u) && act[t] == act[u], disjoint(t, u)),
                 w.actor_busy(t, u));
            for (ResourceId r : job.resources(t))
                if (uses(job, u, r))
                    rule(z3::implies(ran(t) && ran(u), disjoint(t, u)), w.resource_busy(t, u, r));
        }
    // encode_choices: no alternative worked on beside another when the schedule is
    // still one without it, every other task at its own times; the schedule without
    // it as x'_u = x_u and u not in E(o,j), a ref u of t's formula as (x'_u and
    // e_u <= s_t)
    std::function<z3::expr(FormulaView, const std::vector<z3::expr>&, TaskId)> holds =
        [&](FormulaView g, const std::vector<z3::expr>& in, TaskId t) -> z3::expr {
        switch (g.kind()) {
        case FormulaView::Kind::truth:
            return c.bool_val(true);
        case FormulaView::Kind::ref:
            return in[g.task()] && en[g.task()] <= st[t];
        case FormulaView::Kind::all:
        case FormulaView::Kind::any: {
            z3::expr_vector ops(c);
            for (FormulaView op : g)
                ops.push_back(holds(op, in, t));
            return g.kind() == FormulaView::Kind::all ? z3::mk_and(ops) : z3::mk_or(ops);
        }
        }
        return c.bool_val(true);
    };
    for (const auto& p : choice_alternatives(job)) {
        std::vector<z3::expr> used;
        for (const auto& alt : p.tasks) {
            z3::expr_vector any(c);
            for (TaskId u : alt)
                any.push_back(x[u]);
            used.push_back(z3::mk_or(any));
        }
        for (std::size_t j = 0; j < p.tasks.size(); ++j) {
            std::vector<z3::expr> kept;
            for (TaskId u = 0; u < n; ++u)
                kept.push_back(std::binary_search(p.tasks[j].begin(), p.tasks[j].end(), u)
                                   ? c.bool_val(false)
                                   : x[u]);
            z3::expr_vector plan(c), others(c);
            plan.push_back(kept[job.final_task()]);
            for (TaskId t = 0; t < n; ++t)
                plan.push_back(z3::implies(kept[t], holds(job.precedence(t), kept, t)));
            for (std::size_t i = 0; i < p.tasks.size(); ++i)
                if (i != j)
                    others.push_back(used[i]);
            bool words = false; // a Violation is worded only when it can break
            for (TaskId u : p.tasks[j])
                words = words || f.done(u);
            bool other_done = false;
            for (std::size_t i = 0; i < p.tasks.size(); ++i)
                for (TaskId u : p.tasks[i])
                    other_done = other_done || (i != j && f.done(u));
            Violation v = words && other_done ? w.alternatives(p, j)
                                              : Violation{Rule::alternatives, 0, {p.owner}, ""};
            rule(!(used[j] && z3::mk_or(others) && z3::mk_and(plan)), v);
        }
    }
    // encode_routes: r_u (some route from the final task names u) is the final
    // task, or some dependent's r; the graph is acyclic, so this has one solution
    std::vector<z3::expr> route;
    for (TaskId t = 0; t < n; ++t)
        route.push_back(c.bool_const(("route_" + std::string(job.id(t))).c_str()));
    for (TaskId t = 0; t < n; ++t) {
        z3::expr_vector by(c);
        if (t == job.final_task())
            by.push_back(c.bool_val(true));
        for (TaskId v : job.dependents(t))
            by.push_back(route[v]);
        facts.push_back(route[t] == (by.empty() ? c.bool_val(false) : z3::mk_or(by)));
    }
    // a task on a route that ends after the final task starts is no use either
    const TaskId fin = job.final_task();
    for (TaskId t : in_trace) {
        rule(z3::implies(ran(t), route[t]), w.unneeded(t));
        if (t != fin)
            rule(z3::implies(ran(t) && route[t] && ran(fin), en[t] <= st[fin]),
                 f.ran(fin) ? w.too_late(t) : Violation{Rule::unneeded, 0, {t}, ""});
    }
    // encode_plan
    rule(x[job.final_task()], w.final_missing());

    z3::solver solver(c);
    solver.add(facts);
    z3::expr_vector lits(c);
    for (std::size_t i = 0; i < rules.size(); ++i) {
        z3::expr lit = c.bool_const(("r" + std::to_string(i)).c_str());
        solver.add(z3::implies(lit, rules[i].first));
        lits.push_back(lit);
    }
    TraceVerdict verdict;
    std::vector<bool> active(rules.size(), true);
    for (;;) {
        z3::expr_vector assume(c);
        for (std::size_t i = 0; i < rules.size(); ++i)
            if (active[i])
                assume.push_back(lits[static_cast<unsigned>(i)]);
        if (solver.check(assume) != z3::unsat)
            break;
        bool progress = false;
        for (const z3::expr& lit : solver.unsat_core()) {
            std::size_t i = std::stoul(lit.decl().name().str().substr(1));
            z3::expr_vector alone(c);
            alone.push_back(lit);
            if (solver.check(alone) == z3::unsat) {
                verdict.violations.push_back(rules[i].second);
                active[i] = false;
                progress = true;
            }
        }
        if (!progress)
            break; // only conjunctions conflict: cannot happen with every value fixed
    }
    std::sort(verdict.violations.begin(), verdict.violations.end());
    if (smt2) {
        z3::solver plain(c);
        plain.add(facts);
        for (const auto& [e, v] : rules)
            plain.add(e);
        verdict.smt2 = plain.to_smt2();
    }
    return verdict;
}

} // namespace hrcplan::verify
