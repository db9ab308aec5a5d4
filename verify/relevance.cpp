#include <hrcplan/verify/relevance.hpp>

#include <z3++.h>

#include <algorithm>
#include <map>

namespace hrcplan::verify {

namespace {

// φ over the plan, and for each task u it names, φ with u read as absent, in
// size linear in φ times its depth: a node's operands get prefix and suffix
// terms (fresh constants), so that "every operand but the one that names u, and
// that one without u" is three terms, not a copy of the node. (Copying φ_w for
// each u it names made `A | (A & T1) | ... | (A & T2000)` take 16 s and 1.5 GB.)
class Dropped {
  public:
    Dropped(z3::context& c, z3::solver& s, const std::vector<z3::expr>& x) : c_(c), s_(s), x_(x) {}

    struct Node {
        z3::expr value;
        std::map<TaskId, z3::expr> without; ///< per task named below: the value without it
    };

    // recursion over one formula only: the parser bounds its depth
    Node node(FormulaView f) {
        switch (f.kind()) {
        case FormulaView::Kind::truth:
            return {c_.bool_val(true), {}};
        case FormulaView::Kind::ref: {
            Node n{x_[f.task()], {}};
            n.without.emplace(f.task(), c_.bool_val(false));
            return n;
        }
        case FormulaView::Kind::all:
        case FormulaView::Kind::any:
            break;
        }
        const bool all = f.kind() == FormulaView::Kind::all;
        auto op = [&](const z3::expr& a, const z3::expr& b) { return all ? a && b : a || b; };
        std::vector<Node> ops;
        for (FormulaView o : f)
            ops.push_back(node(o));
        const std::size_t k = ops.size();
        z3::expr_vector values(c_);
        for (const auto& o : ops)
            values.push_back(o.value);
        Node n{all ? z3::mk_and(values) : z3::mk_or(values), {}};
        // pre[i]: the operands before i; suf[i]: from i on
        std::vector<z3::expr> pre{c_.bool_val(all)}, suf(k + 1, c_.bool_val(all));
        for (std::size_t i = 0; i < k; ++i)
            pre.push_back(define(op(pre[i], ops[i].value)));
        for (std::size_t i = k; i-- > 0;)
            suf[i] = define(op(ops[i].value, suf[i + 1]));
        std::map<TaskId, std::vector<std::size_t>> where;
        for (std::size_t i = 0; i < k; ++i)
            for (const auto& [u, e] : ops[i].without)
                where[u].push_back(i);
        for (const auto& [u, in] : where) {
            if (in.size() == 1) {
                std::size_t j = in[0];
                n.without.emplace(u, op(op(pre[j], ops[j].without.at(u)), suf[j + 1]));
                continue;
            }
            z3::expr_vector each(c_); // u under several operands: the node, each read without u
            for (std::size_t i = 0; i < k; ++i) {
                auto it = ops[i].without.find(u);
                each.push_back(it != ops[i].without.end() ? it->second : ops[i].value);
            }
            n.without.emplace(u, all ? z3::mk_and(each) : z3::mk_or(each));
        }
        return n;
    }

  private:
    z3::expr define(const z3::expr& e) {
        z3::expr v = c_.bool_const(("d." + std::to_string(fresh_++)).c_str());
        s_.add(v == e);
        return v;
    }

    z3::context& c_;
    z3::solver& s_;
    const std::vector<z3::expr>& x_;
    std::size_t fresh_ = 0;
};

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
    Dropped dropped(c, s, x);
    std::vector<Dropped::Node> phi;
    phi.reserve(n);
    for (TaskId t = 0; t < n; ++t) { // P is a plan
        phi.push_back(dropped.node(job.precedence(t)));
        s.add(z3::implies(x[t], phi.back().value));
    }
    for (TaskId u = 0; u < n; ++u) { // ... and dropping any u != final breaks it
        if (u == final)
            continue;
        z3::expr_vector breaks(c);
        for (TaskId w : job.dependents(u))
            breaks.push_back(x[w] && !phi[w].without.at(u));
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
