#include "plan_sat.hpp"

#include <hrcplan/print.hpp>

#include <z3++.h>

#include <algorithm>
#include <map>
#include <optional>

namespace hrcplan::verify::detail {

struct PlanSat::Impl {
    static constexpr std::size_t minimize_limit = 64;

    struct Rule {
        std::string name;          ///< in the job's words
        TaskId actor_of = no_task; ///< the rule "t has an actor": its words depend on the scenario
    };

    Job job;
    z3::context c;
    z3::solver s;
    std::vector<z3::expr> x;                                   ///< per top-level task
    std::vector<std::vector<std::pair<ActorId, z3::expr>>> on; ///< per task, its candidates
    std::vector<z3::expr> present;                             ///< per actor
    std::map<std::pair<ActorId, int>, z3::expr> at_least;      ///< human a works at level >= L
    std::vector<z3::expr> guards;                              ///< per rule
    z3::expr_vector asserted; ///< as written (the solver's own are preprocessed)
    std::vector<Rule> rules;

    // QF_FD: Z3's SAT solver, incremental under assumptions; on 10,001 tasks it
    // takes 1.5 s where the default solver takes 7 s
    Impl(const Job& j, unsigned timeout_ms) : job(j), s(c, "QF_FD"), asserted(c) {
        z3::params p(c);
        if (timeout_ms)
            p.set("timeout", timeout_ms);
        s.set(p);
        const std::size_t n = job.top_level_count();
        x.reserve(n);
        for (TaskId t = 0; t < n; ++t)
            x.push_back(c.bool_const(("x_" + std::string(job.id(t))).c_str()));
        for (ActorId a = 0; a < job.actor_count(); ++a)
            present.push_back(c.bool_const(("present." + job.actor(a).name).c_str()));
        encode_final();
        encode_precedence();
        encode_actors();
    }

    void add(const z3::expr& e) {
        s.add(e);
        asserted.push_back(e);
    }

    void rule(const z3::expr& e, std::string name, TaskId actor_of = no_task) {
        z3::expr g = c.bool_const(("r." + std::to_string(rules.size())).c_str());
        add(z3::implies(g, e));
        guards.push_back(g);
        rules.push_back({std::move(name), actor_of});
    }

    void encode_final() {
        TaskId f = job.final_task();
        rule(x[f], "the final task " + std::string(job.id(f)) + " must be done");
    }

    // φ over the plan; recursion over one formula only (the parser bounds its depth)
    z3::expr formula(FormulaView f) {
        switch (f.kind()) {
        case FormulaView::Kind::truth:
            return c.bool_val(true);
        case FormulaView::Kind::ref:
            return x[f.task()];
        case FormulaView::Kind::all:
        case FormulaView::Kind::any: {
            z3::expr_vector ops(c);
            for (FormulaView op : f)
                ops.push_back(formula(op));
            return f.kind() == FormulaView::Kind::all ? z3::mk_and(ops) : z3::mk_or(ops);
        }
        }
        return c.bool_val(true);
    }

    void encode_precedence() {
        for (TaskId t = 0; t < job.top_level_count(); ++t)
            if (job.precedence(t).kind() != FormulaView::Kind::truth)
                rule(z3::implies(x[t], formula(job.precedence(t))),
                     std::string(job.id(t)) + " comes after " +
                         print_formula(job, job.precedence(t)));
    }

    z3::expr level_literal(ActorId a, int level) {
        auto [it, fresh] = at_least.try_emplace({a, level}, c.bool_val(true));
        if (fresh)
            it->second =
                c.bool_const(("level." + job.actor(a).name + "." + std::to_string(level)).c_str());
        return it->second;
    }

    // x_t -> some on_{t,a} (tracked: its words are t's inadmissibility in the
    // scenario); on_{t,a} -> a present and, for a human, at t's level (the
    // meaning of on_{t,a}: untracked, the scenario's literals carry the blame)
    void encode_actors() {
        on.resize(job.top_level_count());
        // could a take t in some scenario: the richest one (every actor present, at the top of its
        // levels)
        const Scenario richest = full_scenario(job);
        for (TaskId t = 0; t < job.top_level_count(); ++t) {
            std::string id(job.id(t));
            z3::expr_vector any(c);
            for (ActorId a = 0; a < job.actor_count(); ++a) {
                if (!can_take(job, t, a, richest))
                    continue;
                z3::expr v = c.bool_const(("on_" + id + "." + job.actor(a).name).c_str());
                z3::expr can = present[a];
                if (job.actor(a).kind == ActorKind::human)
                    can = can && level_literal(a, job.level(t));
                add(z3::implies(v, can));
                on[t].emplace_back(a, v);
                any.push_back(v);
            }
            rule(z3::implies(x[t], any.empty() ? c.bool_val(false) : z3::mk_or(any)),
                 id + " has an actor", t);
        }
    }

    z3::expr_vector scenario_literals(const Scenario& sc) {
        z3::expr_vector out(c);
        for (ActorId a = 0; a < job.actor_count(); ++a)
            out.push_back(a < sc.present.size() && sc.present[a] ? present[a] : !present[a]);
        for (const auto& [key, lit] : at_least)
            out.push_back(key.first < sc.level.size() && sc.level[key.first] >= key.second ? lit
                                                                                           : !lit);
        return out;
    }

    z3::expr_vector assumptions(const Scenario& sc) {
        z3::expr_vector out = scenario_literals(sc);
        for (const auto& g : guards)
            out.push_back(g);
        return out;
    }

    // The model's plan, pruned to what the final task needs: an iterative walk,
    // through every operand of `&` and the first satisfied operand of `|`.
    std::vector<std::pair<TaskId, ActorId>> plan(const z3::model& m) {
        const std::size_t n = job.top_level_count();
        std::vector<bool> in(n, false), keep(n, false);
        for (TaskId t = 0; t < n; ++t)
            in[t] = m.eval(x[t], true).is_true();
        auto holds = [&](TaskId u) { return bool(in[u]); };
        std::vector<TaskId> stack{job.final_task()};
        std::vector<FormulaView> ops;
        while (!stack.empty()) {
            TaskId t = stack.back();
            stack.pop_back();
            if (keep[t])
                continue;
            keep[t] = true;
            ops.assign(1, job.precedence(t));
            while (!ops.empty()) {
                FormulaView f = ops.back();
                ops.pop_back();
                switch (f.kind()) {
                case FormulaView::Kind::truth:
                    break;
                case FormulaView::Kind::ref:
                    stack.push_back(f.task());
                    break;
                case FormulaView::Kind::all:
                    for (FormulaView op : f)
                        ops.push_back(op);
                    break;
                case FormulaView::Kind::any:
                    for (FormulaView op : f)
                        if (evaluate(op, holds)) {
                            ops.push_back(op);
                            break;
                        }
                    break;
                }
            }
        }
        std::vector<std::pair<TaskId, ActorId>> out;
        for (TaskId t : job.topological_order()) {
            if (!keep[t])
                continue;
            ActorId actor = 0;
            for (const auto& [a, v] : on[t])
                if (m.eval(v, true).is_true()) {
                    actor = a;
                    break;
                }
            out.emplace_back(t, actor);
        }
        return out;
    }

    static std::optional<std::size_t> rule_index(const z3::expr& lit) {
        std::string name = lit.decl().name().str();
        if (name.rfind("r.", 0) != 0)
            return std::nullopt; // a scenario's literal: the scenario itself, not a reason
        return std::stoul(name.substr(2));
    }

    // The rules of the last unsat core, made minimal by deletion when there are
    // few (each one dropped in turn: still unsat without it, it goes). Z3's own
    // core.minimize does the same at any size, which on a long chain (every rule
    // needed) took more than 10 s; a large core is reported as Z3 gives it.
    std::vector<std::size_t> minimal_core(const Scenario& sc) {
        auto rules_of = [](const z3::expr_vector& core) {
            std::vector<std::size_t> out;
            for (const auto& lit : core)
                if (auto i = rule_index(lit))
                    out.push_back(*i);
            std::sort(out.begin(), out.end());
            return out;
        };
        std::vector<std::size_t> kept = rules_of(s.unsat_core());
        if (kept.size() > minimize_limit)
            return kept;
        for (std::size_t i = 0; i < kept.size();) {
            z3::expr_vector trial = scenario_literals(sc);
            for (std::size_t k = 0; k < kept.size(); ++k)
                if (k != i)
                    trial.push_back(guards[kept[k]]);
            if (s.check(trial) != z3::unsat) {
                ++i; // needed (or undecided: kept, to be safe)
                continue;
            }
            // the new core lies within the trial and holds every rule already
            // found needed (without one of them the trial is satisfiable)
            std::vector<std::size_t> smaller = rules_of(s.unsat_core());
            std::vector<std::size_t> next;
            for (std::size_t k = 0; k < kept.size(); ++k)
                if (k < i || (k > i && std::binary_search(smaller.begin(), smaller.end(), kept[k])))
                    next.push_back(kept[k]);
            kept = std::move(next);
        }
        return kept;
    }

    std::vector<std::string> why(const std::vector<std::size_t>& core, const Scenario& sc) {
        std::vector<std::string> out;
        for (std::size_t index : core) {
            const Rule& r = rules.at(index);
            std::string w =
                r.actor_of == no_task ? r.name : inadmissible_reason(job, r.actor_of, sc);
            if (!w.empty() && std::find(out.begin(), out.end(), w) == out.end())
                out.push_back(std::move(w));
        }
        std::sort(out.begin(), out.end()); // Z3's order is not stable across versions
        std::stable_partition(out.begin(), out.end(), [](const std::string& w) {
            return w.find(" needs ") != std::string::npos;
        });
        return out;
    }

    std::string smt2(const z3::expr_vector& assume) {
        z3::solver text(c);
        for (const auto& e : asserted)
            text.add(e);
        for (const auto& e : assume)
            text.add(e);
        return text.to_smt2();
    }
};

PlanSat::PlanSat(const Job& job, unsigned timeout_ms)
    : impl_(std::make_unique<Impl>(job, timeout_ms)) {}

PlanSat::~PlanSat() = default;

PlanAnswer PlanSat::check(const Scenario& sc, bool smt2) {
    Impl& i = *impl_;
    PlanAnswer r;
    z3::expr_vector assume = i.assumptions(sc);
    switch (i.s.check(assume)) {
    case z3::sat:
        r.verdict = PlanAnswer::Verdict::feasible;
        r.plan = i.plan(i.s.get_model());
        break;
    case z3::unsat:
        r.verdict = PlanAnswer::Verdict::infeasible;
        r.why = i.why(i.minimal_core(sc), sc);
        break;
    case z3::unknown:
        break;
    }
    if (smt2)
        r.smt2 = i.smt2(assume);
    return r;
}

std::vector<ScheduledTask> list_schedule(const Job& job,
                                         const std::vector<std::pair<TaskId, ActorId>>& plan) {
    const std::size_t n = job.top_level_count();
    std::vector<bool> in(n, false);
    std::vector<double> end(n, 0);
    for (const auto& [t, a] : plan)
        in[t] = true;
    std::vector<double> actor_free(job.actor_count(), 0), resource_free(job.resource_count(), 0);
    std::vector<ScheduledTask> out;
    for (const auto& [t, a] : plan) {
        double start = a < actor_free.size() ? actor_free[a] : 0;
        for_each_ref(job.precedence(t), [&](TaskId u) {
            if (in[u])
                start = std::max(start, end[u]);
        });
        for (ResourceId r : job.resources(t))
            start = std::max(start, resource_free[r]);
        end[t] = start + job.duration(t);
        if (a < actor_free.size())
            actor_free[a] = end[t];
        for (ResourceId r : job.resources(t))
            resource_free[r] = end[t];
        out.push_back({t, a, start, end[t]});
    }
    std::stable_sort(out.begin(), out.end(), [](const ScheduledTask& a, const ScheduledTask& b) {
        return a.start < b.start;
    });
    return out;
}

} // namespace hrcplan::verify::detail
