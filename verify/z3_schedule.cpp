// The Z3 encoding of docs/semantics.md#15-the-z3-encoding-in-brief. Per task t: x_t (t is in the
// schedule), s_t (its start), e_t = s_t + d_t; per candidate actor a: on_{t,a}.
// Everything stays in difference logic (docs/cli.md#the-timed-encoding-schedule-and-replay):
// precedence reads a ref u as (x_u and e_u <= s_t), and each actor and resource runs one
// task at a time.
#include <hrcplan/print.hpp>
#include <hrcplan/scenario.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <z3++.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>

namespace hrcplan::verify {

namespace {

constexpr double scale = 1000; // durations in thousandths: integers for QF_IDL

class Encoding {
  public:
    Encoding(const Job& job, const Scenario& s, z3::context& c) : job_(job), s_(s), c_(c) {
        const std::size_t n = job.top_level_count();
        for (TaskId t = 0; t < n; ++t) {
            std::string id(job.id(t));
            x_.push_back(c.bool_const(("x_" + id).c_str()));
            start_.push_back(c.int_const(("s_" + id).c_str()));
            duration_.push_back(static_cast<std::int64_t>(std::llround(job.duration(t) * scale)));
        }
        encode_plan();
        encode_precedence();
        encode_admissibility();
        encode_actors();
        encode_resources();
        encode_durations();
    }

    /// Named assertions: the name says, in the job's words, what rule it is.
    const std::vector<std::pair<z3::expr, std::string>>& assertions() const { return assertions_; }
    z3::expr end(TaskId t) const { return start_[t] + c_.int_val(duration_[t]); }
    const z3::expr& in_plan(TaskId t) const { return x_[t]; }
    const z3::expr& start(TaskId t) const { return start_[t]; }
    const std::vector<std::pair<ActorId, z3::expr>>& candidates(TaskId t) const {
        return on_.at(t);
    }

  private:
    void add(z3::expr e, std::string name) {
        assertions_.emplace_back(std::move(e), std::move(name));
    }

    void encode_plan() {
        TaskId f = job_.final_task();
        add(x_[f], "the final task " + std::string(job_.id(f)) + " must be done");
    }

    z3::expr formula(FormulaView f, TaskId t) {
        switch (f.kind()) {
        case FormulaView::Kind::truth:
            return c_.bool_val(true);
        case FormulaView::Kind::ref:
            return x_[f.task()] && end(f.task()) <= start_[t];
        case FormulaView::Kind::all:
        case FormulaView::Kind::any: {
            z3::expr_vector ops(c_);
            for (FormulaView op : f)
                ops.push_back(formula(op, t));
            return f.kind() == FormulaView::Kind::all ? z3::mk_and(ops) : z3::mk_or(ops);
        }
        }
        return c_.bool_val(true);
    }

    void encode_precedence() {
        for (TaskId t = 0; t < job_.top_level_count(); ++t)
            if (job_.precedence(t).kind() != FormulaView::Kind::truth)
                add(z3::implies(x_[t], formula(job_.precedence(t), t)),
                    std::string(job_.id(t)) + " comes after " +
                        print_formula(job_, job_.precedence(t)));
    }

    // Who can take t in the scenario: present, the right actor or kind, level high enough.
    void encode_admissibility() {
        for (TaskId t = 0; t < job_.top_level_count(); ++t) {
            std::string id(job_.id(t));
            auto& on = on_[t];
            for (ActorId a = 0; a < job_.actor_count(); ++a)
                if (can_take(job_, t, a, s_))
                    on.emplace_back(a,
                                    c_.bool_const(("on_" + id + "_" + job_.actor(a).name).c_str()));
            if (on.empty()) {
                add(!x_[t], inadmissible_reason(job_, t, s_));
                continue;
            }
            z3::expr_vector any(c_);
            for (auto& [a, v] : on) {
                any.push_back(v);
                add(z3::implies(v, x_[t]), id + " runs on an actor only when scheduled");
            }
            add(z3::implies(x_[t], z3::mk_or(any)), id + " has an actor");
            for (std::size_t i = 0; i < on.size(); ++i)
                for (std::size_t j = i + 1; j < on.size(); ++j)
                    add(!(on[i].second && on[j].second), id + " has one actor");
        }
    }

    // u must end before t starts whenever t runs: u is under `&`s only in φ_t
    // (transitively). Such pairs need no no-overlap constraint
    // (docs/semantics.md#15-the-z3-encoding-in-brief).
    bool ordered(TaskId t, TaskId u) {
        if (required_.empty()) {
            const std::size_t n = job_.top_level_count();
            required_.assign(n, std::vector<bool>(n, false));
            for (TaskId v : job_.topological_order()) {
                std::vector<FormulaView> stack{job_.precedence(v)};
                while (!stack.empty()) {
                    FormulaView f = stack.back();
                    stack.pop_back();
                    if (f.is_ref()) {
                        required_[v][f.task()] = true;
                        for (TaskId w = 0; w < n; ++w)
                            if (required_[f.task()][w])
                                required_[v][w] = true;
                    } else if (f.kind() == FormulaView::Kind::all) {
                        for (FormulaView op : f)
                            stack.push_back(op);
                    }
                }
            }
        }
        return required_[t][u] || required_[u][t];
    }

    void no_overlap(TaskId t, TaskId u, const z3::expr& both, const std::string& what) {
        if (ordered(t, u))
            return;
        add(z3::implies(both, end(t) <= start_[u] || end(u) <= start_[t]), what);
    }

    void encode_actors() {
        const std::size_t n = job_.top_level_count();
        for (TaskId t = 0; t < n; ++t)
            for (TaskId u = t + 1; u < n; ++u)
                for (auto& [a, vt] : on_[t])
                    for (auto& [b, vu] : on_[u])
                        if (a == b)
                            no_overlap(t, u, vt && vu,
                                       job_.actor(a).name + " does one task at a time");
    }

    void encode_resources() {
        const std::size_t n = job_.top_level_count();
        for (TaskId t = 0; t < n; ++t)
            for (TaskId u = t + 1; u < n; ++u)
                for (ResourceId r : job_.resources(t)) {
                    auto ru = job_.resources(u);
                    if (std::find(ru.begin(), ru.end(), r) != ru.end())
                        no_overlap(t, u, x_[t] && x_[u],
                                   std::string(job_.resource_name(r)) +
                                       " is held by one task at a time");
                }
    }

    void encode_durations() {
        for (TaskId t = 0; t < job_.top_level_count(); ++t)
            add(start_[t] >= 0, "time starts at 0");
    }

    const Job& job_;
    const Scenario& s_;
    z3::context& c_;
    std::vector<z3::expr> x_, start_;
    std::vector<std::int64_t> duration_; // thousandths: up to 1e12, beyond 32 bits
    std::map<TaskId, std::vector<std::pair<ActorId, z3::expr>>> on_;
    std::vector<std::pair<z3::expr, std::string>> assertions_;
    std::vector<std::vector<bool>> required_;
};

// Z3's model may put work in the plan that nothing needs: a second alternative of
// a choice beside the one that is used, or a task no route from the final task
// reaches. `replay` refuses such a schedule (rules alternatives and unneeded), and
// a cell would never do it. So every task the plan can do without goes, dependents
// first (reverse topological order), until none can: the plan that is left is
// minimal (no task, and so no alternative's tasks, can go), its times are Z3's,
// and its makespan is at most Z3's (docs/semantics.md, "The Z3 encoding").
void drop_unused(const Job& job, ScheduleResult& r) {
    const std::size_t n = job.top_level_count();
    std::vector<char> kept(n, 0);
    std::vector<double> start(n, 0), end(n, 0);
    for (const ScheduledTask& t : r.schedule) {
        kept[t.task] = 1;
        start[t.task] = t.start;
        end[t.task] = t.end;
    }
    auto holds = [&](TaskId v) {
        return evaluate(job.precedence(v), [&](TaskId u) { return kept[u] && end[u] <= start[v]; });
    };
    // One pass suffices: dropping t can only make its own dependencies droppable,
    // and they come later in this order; dropping a task never lets an earlier
    // one go (precedence formulas are monotone).
    auto topo = job.topological_order();
    for (auto it = topo.rbegin(); it != topo.rend(); ++it) {
        const TaskId t = *it;
        if (!kept[t] || t == job.final_task())
            continue;
        kept[t] = 0; // only the tasks that name t can lose their precedence
        for (TaskId v : job.dependents(t))
            if (kept[v] && !holds(v)) {
                kept[t] = 1;
                break;
            }
    }
    std::erase_if(r.schedule, [&](const ScheduledTask& t) { return !kept[t.task]; });
    r.makespan = 0;
    for (const ScheduledTask& t : r.schedule)
        r.makespan = std::max(r.makespan, t.end);
}

template <class Model> ScheduleResult witness(const Job& job, const Encoding& enc, const Model& m) {
    ScheduleResult r;
    r.feasible = true;
    for (TaskId t = 0; t < job.top_level_count(); ++t) {
        if (!m.eval(enc.in_plan(t), true).is_true())
            continue;
        ScheduledTask st;
        st.task = t;
        st.start = static_cast<double>(m.eval(enc.start(t), true).get_numeral_int64()) / scale;
        st.end = static_cast<double>(m.eval(enc.end(t), true).get_numeral_int64()) / scale;
        for (const auto& [a, v] : enc.candidates(t))
            if (m.eval(v, true).is_true())
                st.actor = a;
        r.makespan = std::max(r.makespan, st.end);
        r.schedule.push_back(st);
    }
    std::stable_sort(
        r.schedule.begin(), r.schedule.end(),
        [](const ScheduledTask& a, const ScheduledTask& b) { return a.start < b.start; });
    drop_unused(job, r);
    return r;
}

} // namespace

ScheduleResult z3_schedule(const Job& job, const Scenario& scenario,
                           const ScheduleOptions& options) {
    z3::context c;
    Encoding enc(job, scenario, c);
    z3::params p(c);
    if (options.timeout_ms)
        p.set("timeout", options.timeout_ms);
    if (!options.optimal) {
        // First without tracking literals (they cost on large jobs: tests/bench/z3_bench);
        // only an unsat answer is asked again, tracked, for its core.
        z3::solver plain(c);
        plain.set(p);
        for (const auto& [e, name] : enc.assertions())
            plain.add(e);
        ScheduleResult r;
        auto first = plain.check();
        if (first == z3::sat)
            r = witness(job, enc, plain.get_model());
        else if (first == z3::unknown)
            r.timed_out = true;
        if (options.smt2)
            r.smt2 = plain.to_smt2();
        if (first != z3::unsat)
            return r;
        z3::solver s(c);
        if (options.minimize_core)
            p.set("core.minimize", true);
        s.set(p);
        std::map<std::string, std::string> reason; // tracking literal -> rule
        for (std::size_t i = 0; i < enc.assertions().size(); ++i) {
            const auto& [e, name] = enc.assertions()[i];
            std::string label = "a" + std::to_string(i);
            reason[label] = name;
            s.add(e, label.c_str());
        }
        switch (s.check()) {
        case z3::sat: // cannot be: the same assertions were unsat
            break;
        case z3::unsat:
            // the rules in the core; the inadmissible tasks first, they are the cause
            for (const auto& lit : s.unsat_core()) {
                const std::string& why = reason[lit.to_string()];
                if (std::find(r.why.begin(), r.why.end(), why) == r.why.end())
                    r.why.push_back(why);
            }
            std::sort(r.why.begin(), r.why.end()); // Z3's order is not stable across versions
            std::stable_partition(r.why.begin(), r.why.end(), [](const std::string& w) {
                return w.find(" needs ") != std::string::npos;
            });
            break;
        case z3::unknown:
            r.timed_out = true;
            break;
        }
        return r;
    }
    z3::optimize o(c);
    o.set(p);
    z3::expr makespan = c.int_const("makespan");
    for (const auto& [e, name] : enc.assertions())
        o.add(e);
    for (TaskId t = 0; t < job.top_level_count(); ++t)
        o.add(z3::implies(enc.in_plan(t), enc.end(t) <= makespan));
    o.add(makespan >= 0);
    if (options.upper_bound)
        o.add(makespan <=
              c.int_val(static_cast<int64_t>(std::llround(*options.upper_bound * scale))));
    o.minimize(makespan);
    ScheduleResult r;
    auto verdict = o.check();
    if (verdict == z3::sat) {
        r = witness(job, enc, o.get_model());
        r.proven_optimal = true;
    } else if (verdict == z3::unknown) {
        r.timed_out = true;
    } else {
        // no schedule: the reasons come from the tracked, unoptimised query's core
        // (z3::optimize gives none); an upper bound alone cannot be the cause, as the
        // caller's bound is a makespan some schedule has, but say so if it ever is
        ScheduleOptions plain = options;
        plain.optimal = false;
        plain.smt2 = false;
        ScheduleResult why = z3_schedule(job, scenario, plain);
        if (why.feasible && options.upper_bound)
            r.why = {"no schedule ends by " + std::to_string(*options.upper_bound)};
        else
            r.why = std::move(why.why);
        r.timed_out = why.timed_out;
    }
    if (options.smt2) {
        std::ostringstream text;
        text << o << "(check-sat)\n";
        r.smt2 = text.str();
    }
    return r;
}

} // namespace hrcplan::verify
