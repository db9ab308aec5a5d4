#include <hrcplan/verify/relevance.hpp>

#include <z3++.h>

#include <algorithm>

namespace hrcplan::verify {

namespace {

// φ over the plan, with `dropped` read as absent.
z3::expr formula(z3::context& c, FormulaView f, const std::vector<z3::expr>& x, TaskId dropped) {
    switch (f.kind()) {
    case FormulaView::Kind::truth:
        return c.bool_val(true);
    case FormulaView::Kind::ref:
        return f.task() == dropped ? c.bool_val(false) : x[f.task()];
    case FormulaView::Kind::all:
    case FormulaView::Kind::any: {
        z3::expr_vector ops(c);
        for (FormulaView op : f)
            ops.push_back(formula(c, op, x, dropped));
        return f.kind() == FormulaView::Kind::all ? z3::mk_and(ops) : z3::mk_or(ops);
    }
    }
    return c.bool_val(true);
}

// A certificate without Z3: a plan that holds t, made smaller by dropping
// tasks one at a time while it stays a plan, until none but t and the final
// task can go; if t cannot go either, no task can be dropped and the plan is
// minimal (relevance.hpp), so every task in it is relevant. It starts from every
// task (a plan: each formula holds when every task is in), tries the tasks
// already known relevant first (so that the unknown ones stay and are settled
// with t), each group dependents first. Linear in the job per pass; it may
// fail for a relevant task (the order matters), which Z3 then decides.
class Greedy {
public:
    explicit Greedy(const Job& job) : job_(job), in_(job.top_level_count()) {}

    bool minimal_plan_with(TaskId t, const std::vector<bool>& relevant) {
        std::fill(in_.begin(), in_.end(), true);
        order_.clear();
        auto topo = job_.topological_order();
        for (int known = 1; known >= 0; --known)
            for (auto it = topo.rbegin(); it != topo.rend(); ++it)
                if (bool(relevant[*it]) == bool(known))
                    order_.push_back(*it);
        for (bool changed = true; changed;) {
            changed = false;
            for (TaskId u : order_)
                if (u != t && u != job_.final_task() && in_[u] && droppable(u)) {
                    in_[u] = false;
                    changed = true;
                }
        }
        return t != job_.final_task() ? !droppable(t) : true;
    }

    const std::vector<bool>& plan() const { return in_; }

private:
    // still a plan without u: every dependent in the plan keeps its formula
    bool droppable(TaskId u) const {
        for (TaskId w : job_.dependents(u))
            if (in_[w] && !evaluate(job_.precedence(w), [&](TaskId v) { return v != u && in_[v]; }))
                return false;
        return true;
    }

    const Job& job_;
    std::vector<bool> in_;
    std::vector<TaskId> order_;
};

} // namespace

std::vector<TaskId> irrelevant_tasks(const Job& job) {
    const std::size_t n = job.top_level_count();
    if (n == 0 || job.final_task() == no_task)
        return {};
    std::vector<bool> relevant(n, false);
    Greedy greedy(job);
    for (TaskId t = 0; t < n; ++t)
        if (!relevant[t] && greedy.minimal_plan_with(t, relevant))
            for (TaskId u = 0; u < n; ++u)
                if (greedy.plan()[u])
                    relevant[u] = true;
    if (std::all_of(relevant.begin(), relevant.end(), [](bool b) { return b; }))
        return {};
    z3::context c;
    z3::solver s(c);
    std::vector<z3::expr> x;
    for (TaskId t = 0; t < n; ++t)
        x.push_back(c.bool_const(("x_" + std::string(job.id(t))).c_str()));
    TaskId final = job.final_task();
    s.add(x[final]);
    for (TaskId t = 0; t < n; ++t) // P is a plan
        s.add(z3::implies(x[t], formula(c, job.precedence(t), x, no_task)));
    for (TaskId u = 0; u < n; ++u) { // ... and dropping any u != final breaks it
        if (u == final)
            continue;
        z3::expr_vector breaks(c);
        for (TaskId w : job.dependents(u))
            breaks.push_back(x[w] && !formula(c, job.precedence(w), x, u));
        s.add(z3::implies(x[u], breaks.empty() ? c.bool_val(false) : z3::mk_or(breaks)));
    }
    // Each model is a minimal plan, so every task in it is relevant: one answer
    // settles many questions, and only the tasks no model has held yet are asked.
    std::vector<TaskId> out;
    for (TaskId t = 0; t < n; ++t) {
        if (relevant[t])
            continue;
        z3::expr_vector assume(c);
        assume.push_back(x[t]);
        switch (s.check(assume)) {
        case z3::unsat:
            out.push_back(t);
            break;
        case z3::sat: {
            z3::model m = s.get_model();
            for (TaskId u = t; u < n; ++u)
                if (!relevant[u] && m.eval(x[u], true).is_true())
                    relevant[u] = true;
            break;
        }
        case z3::unknown: // cannot be without a timeout; say nothing rather than guess
            break;
        }
    }
    return out;
}

} // namespace hrcplan::verify
