#include <hrcplan/verify/checks.hpp>

#include <algorithm>
#include <set>

namespace hrcplan::verify {

std::vector<bool> achievable_tasks(const Job& job, const Scenario& s) {
    std::vector<bool> ok(job.top_level_count(), false);
    for (TaskId t : job.topological_order())
        ok[t] = admissible(job, t, s) &&
                evaluate(job.precedence(t), [&](TaskId u) { return bool(ok[u]); });
    return ok;
}

bool feasible(const Job& job, const Scenario& s) {
    if (job.final_task() == no_task)
        return false;
    return achievable_tasks(job, s)[job.final_task()];
}

namespace {

struct Blockers {
    const Job& job;
    const Scenario& s;
    const std::vector<bool>& ok;
    std::vector<bool> visited;
    std::set<TaskId> inadmissible;

    std::vector<TaskId> stack; ///< tasks to visit: the walk is iterative (deep chains)

    void task(TaskId first) {
        stack.push_back(first);
        while (!stack.empty()) {
            TaskId t = stack.back();
            stack.pop_back();
            if (visited[t])
                continue;
            visited[t] = true;
            if (!admissible(job, t, s)) {
                inadmissible.insert(t);
                continue;
            }
            formula(job.precedence(t));
        }
    }

    // recursion over one formula only: the parser bounds a formula's depth
    void formula(FormulaView f) {
        switch (f.kind()) {
        case FormulaView::Kind::truth:
            return;
        case FormulaView::Kind::ref:
            if (!ok[f.task()])
                stack.push_back(f.task());
            return;
        case FormulaView::Kind::all:
        case FormulaView::Kind::any: // every operand of a failed `|` failed: all are to blame
            for (FormulaView op : f)
                if (!evaluate(op, [&](TaskId u) { return bool(ok[u]); }))
                    formula(op);
            return;
        }
    }
};

} // namespace

std::vector<std::string> blocking_reasons(const Job& job, const Scenario& s,
                                          const std::vector<bool>& achievable) {
    Blockers b{job, s, achievable, std::vector<bool>(job.top_level_count(), false), {}, {}};
    b.task(job.final_task());
    std::vector<std::string> out;
    for (TaskId t : b.inadmissible)
        out.push_back(inadmissible_reason(job, t, s));
    return out;
}

std::vector<InfeasibleClass> infeasible_scenarios(const Job& job) {
    std::vector<Scenario> space = scenario_space(job);
    std::vector<bool> infeasible(space.size());
    for (std::size_t i = 0; i < space.size(); ++i) {
        // Monotonicity: below a known infeasible scenario everything is infeasible.
        bool below_known = false;
        for (std::size_t j = 0; j < i && !below_known; ++j)
            below_known = infeasible[j] && dominated_by(job, space[i], space[j]);
        infeasible[i] = below_known || !feasible(job, space[i]);
    }
    std::vector<InfeasibleClass> out;
    for (std::size_t i = 0; i < space.size(); ++i) {
        if (!infeasible[i])
            continue;
        bool maximal = true;
        for (std::size_t j = 0; j < space.size() && maximal; ++j)
            if (j != i && infeasible[j] && dominated_by(job, space[i], space[j]) &&
                !(space[i] == space[j]))
                maximal = false;
        if (!maximal)
            continue;
        InfeasibleClass c;
        c.scenario = space[i];
        for (std::size_t j = 0; j < space.size() && !c.has_lower; ++j)
            c.has_lower = j != i && dominated_by(job, space[j], space[i]);
        c.why = blocking_reasons(job, space[i], achievable_tasks(job, space[i]));
        out.push_back(std::move(c));
    }
    return out;
}

} // namespace hrcplan::verify
