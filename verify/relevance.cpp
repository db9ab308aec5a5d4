#include <hrcplan/verify/relevance.hpp>

#include <z3++.h>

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

} // namespace

std::vector<TaskId> irrelevant_tasks(const Job& job) {
    const std::size_t n = job.top_level_count();
    if (n == 0 || job.final_task() == no_task)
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
    std::vector<bool> relevant(n, false);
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
