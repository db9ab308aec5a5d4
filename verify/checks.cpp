#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/relevance.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include "plan_sat.hpp"

#include <algorithm>
#include <chrono>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/breadth_first_search.hpp>

#include <map>

namespace hrcplan::verify {

namespace {
constexpr std::size_t enumeration_limit = 4096;

Scenario poorest_scenario(const Job& job) {
    Scenario s = full_scenario(job);
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        s.present[a] = !job.actor(a).optional;
        s.level[a] = job.actor(a).min_level;
    }
    return s;
}

std::string join(const std::vector<std::string>& parts, std::string_view sep) {
    std::string out;
    for (std::size_t i = 0; i < parts.size(); ++i)
        out += (i ? std::string(sep) : std::string()) + parts[i];
    return out;
}
} // namespace

std::vector<TaskId> unreachable_tasks(const Job& job) {
    using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS>;
    const std::size_t n = job.top_level_count();
    if (n == 0 || job.final_task() == no_task)
        return {};
    Graph g(n);
    for (TaskId t = 0; t < n; ++t)
        for_each_ref(job.precedence(t), [&](TaskId u) { boost::add_edge(t, u, g); });
    std::vector<boost::default_color_type> color(n, boost::white_color);
    boost::breadth_first_search(g, job.final_task(),
                                boost::color_map(boost::make_iterator_property_map(
                                    color.begin(), boost::get(boost::vertex_index, g))));
    std::vector<TaskId> out;
    for (TaskId t = 0; t < n; ++t)
        if (color[t] == boost::white_color)
            out.push_back(t);
    return out;
}

namespace {

// `T2 needs R (absent); T3 needs level 2 (unsat core: ...)`: the inadmissible
// tasks the core names, then the rules that tie them to the final task.
std::vector<std::string> core_reasons(const std::vector<std::string>& why) {
    std::vector<std::string> tasks, rules;
    for (const auto& w : why)
        (w.find(" needs ") != std::string::npos ? tasks : rules).push_back(w);
    std::sort(tasks.begin(), tasks.end());
    std::sort(rules.begin(), rules.end());
    // a long chain's core holds every link: name a few, count the rest
    constexpr std::size_t shown = 12;
    std::size_t more = rules.size() > shown ? rules.size() - shown : 0;
    if (more)
        rules.resize(shown);
    if (!rules.empty())
        tasks.push_back("by the rules " + join(rules, ", ") +
                        (more ? " and " + std::to_string(more) + " more" : "") +
                        " (Z3's unsat core)");
    return tasks;
}

void check_scenarios(const Job& job, Diagnostics& d, unsigned timeout_ms = 10000) {
    const std::size_t size = scenario_space_size(job);
    std::string final_id(job.id(job.final_task()));
    // Z3 judges every scenario too when the space is small enough; its core gives the reasons
    std::vector<ScenarioVerdict> verdicts;
    if (size <= z3_scenario_limit && job.top_level_count() <= z3_task_limit)
        verdicts = scenario_verdicts(job, false, timeout_ms);
    std::size_t timeouts = 0;
    for (const auto& v : verdicts) {
        if (v.timed_out)
            ++timeouts;
        else if (v.z3 != v.fixpoint)
            d.error("z3-disagrees",
                    "internal error: in scenario " + describe(job, v.scenario) +
                        " Z3 finds the job " + (v.z3 ? "feasible" : "infeasible") +
                        " and the fixpoint check " + (v.fixpoint ? "feasible" : "infeasible") +
                        "; please report it",
                    job.pos(job.final_task()));
    }
    if (timeouts)
        d.warning("z3-timeout",
                  std::to_string(timeouts) +
                      " scenarios were not decided by Z3 in time; the fixpoint "
                      "check alone judged them",
                  job.pos());
    // Feasibility is monotone in actors and levels: when the poorest scenario of
    // the space is feasible, every scenario is.
    if (feasible(job, poorest_scenario(job)))
        return;
    auto report = [&](const InfeasibleClass& c) {
        std::vector<std::string> why = c.why;
        for (const auto& v : verdicts)
            if (v.scenario == c.scenario && !v.timed_out && !v.z3 && !v.why.empty())
                why = core_reasons(v.why);
        std::string msg = "scenario " + describe(job, c.scenario);
        if (c.has_lower)
            msg += " (and any with fewer actors or lower levels)";
        msg += ": final task " + final_id + " cannot be reached";
        if (!why.empty())
            msg += ": " + join(why, "; ");
        d.error("infeasible-scenario", msg, job.pos(job.final_task()));
    };
    if (size > enumeration_limit) {
        Scenario s = poorest_scenario(job);
        d.warning("scenario-space",
                  "the scenario space has " + std::to_string(size) + " scenarios, more than the " +
                      std::to_string(enumeration_limit) +
                      " enumerated; only the poorest one is reported",
                  job.pos());
        report({s, false, blocking_reasons(job, s, achievable_tasks(job, s))});
        return;
    }
    for (const auto& c : infeasible_scenarios(job))
        report(c);
}

TaskId root_owner(const Job& job, TaskId t) {
    while (!job.is_top_level(t))
        t = job.block(job.block_of(t)).owner;
    return t;
}

// Whether a recovery block can run to its end in scenario s: every exit (a task of
// the block that no other task of it names; the served task waits for all of them)
// achievable by the block's own tasks, each admissible, under their formulas. A `|`
// inside a block is a choice like any other (docs/semantics.md#9-recovery): an inadmissible
// alternative does not stop the block while another can run. Formulas name tasks of
// the block, or nothing outside it that the owner did not need already. A least
// fixpoint, so that nothing counts as achievable through a cycle.
bool block_can_run(const Job& job, BlockId b, const Scenario& s) {
    const Block& blk = job.block(b);
    std::vector<char> ok(blk.count, 0);
    for (bool changed = true; changed;) {
        changed = false;
        for (TaskId x = blk.first; x < blk.first + blk.count; ++x) {
            if (ok[x - blk.first] || !admissible(job, x, s))
                continue;
            if (evaluate(job.precedence(x), [&](TaskId u) {
                    return u < blk.first || u >= blk.first + blk.count || ok[u - blk.first] != 0;
                })) {
                ok[x - blk.first] = 1;
                changed = true;
            }
        }
    }
    for (TaskId e : job.block_exits(b))
        if (!ok[e - blk.first])
            return false;
    return true;
}

void check_recovery(const Job& job, Diagnostics& d) {
    if (job.block_count() == 0)
        return;
    std::vector<Scenario> space = scenario_space(job, enumeration_limit);
    if (space.empty())
        return; // too large; reported by check_scenarios when it matters
    std::vector<std::vector<bool>> achievable;
    achievable.reserve(space.size());
    for (const auto& s : space)
        achievable.push_back(achievable_tasks(job, s));
    for (BlockId b = 0; b < job.block_count(); ++b) {
        const Block& blk = job.block(b);
        TaskId root = root_owner(job, blk.owner);
        std::vector<std::size_t> failing;
        for (std::size_t i = 0; i < space.size(); ++i) {
            if (!achievable[i][root])
                continue;
            if (!block_can_run(job, b, space[i]))
                failing.push_back(i);
        }
        for (std::size_t i : failing) {
            bool maximal = true, stands_for_more = false;
            for (std::size_t j : failing) {
                if (j != i && dominated_by(job, space[i], space[j]))
                    maximal = false;
                if (j != i && dominated_by(job, space[j], space[i]))
                    stands_for_more = true;
            }
            if (!maximal)
                continue;
            std::vector<std::string> why;
            SourcePos pos = job.pos(blk.first);
            bool first = true;
            for (TaskId x = blk.first; x < blk.first + blk.count; ++x) {
                std::string r = inadmissible_reason(job, x, space[i]);
                if (r.empty())
                    continue;
                if (first)
                    pos = job.pos(x);
                first = false;
                why.push_back(r);
            }
            std::string owner = job.qualified_id(blk.owner);
            d.error("recovery-inadmissible",
                    "scenario " + describe(job, space[i]) +
                        (stands_for_more ? " (and any with fewer actors or lower levels)" : "") +
                        ": the " + std::string(to_string(blk.kind)) + " path of " + owner +
                        " cannot run where " + owner + " can: " + join(why, "; "),
                    pos);
        }
    }
}

} // namespace

std::vector<ScenarioVerdict> scenario_verdicts(const Job& job, bool smt2, unsigned timeout_ms) {
    std::vector<ScenarioVerdict> out;
    if (scenario_space_size(job) > z3_scenario_limit || job.final_task() == no_task)
        return out;
    // one Boolean encoding, each scenario as assumptions
    // (docs/semantics.md#check-asks-about-plans-not-time-issue-12)
    detail::PlanSat sat(job, timeout_ms);
    for (const Scenario& s : scenario_space(job, z3_scenario_limit)) {
        ScenarioVerdict v;
        v.scenario = s;
        v.fixpoint = feasible(job, s);
        detail::PlanAnswer r = sat.check(s, smt2);
        v.z3 = r.verdict == detail::PlanAnswer::Verdict::feasible;
        v.timed_out = r.verdict == detail::PlanAnswer::Verdict::unknown;
        v.why = std::move(r.why);
        for (const auto& t : detail::list_schedule(job, r.plan)) {
            v.witness.emplace_back(t.task, t.actor);
            v.start.push_back(t.start);
            v.makespan = std::max(v.makespan, t.end);
        }
        v.smt2 = std::move(r.smt2);
        out.push_back(std::move(v));
    }
    return out;
}

namespace {

// docs/semantics.md#9-recovery: a restore path runs before a retry. Without retries, a
// restorable failure goes to the correct path (or fails the task); only the loss
// of an optional actor mid-task still restores and retries it.
void check_unused_restore(const Job& job, Diagnostics& d) {
    for (TaskId t = 0; t < job.task_count(); ++t) {
        if (job.restore_block(t) == no_block || job.retries(t) > 0)
            continue;
        bool losable = false;
        for (ActorId a = 0; a < job.actor_count(); ++a)
            if (job.actor(a).optional) {
                Scenario all;
                all.present.assign(job.actor_count(), true);
                all.level.assign(job.actor_count(), 0);
                for (ActorId b = 0; b < job.actor_count(); ++b)
                    all.level[b] = job.actor(b).max_level;
                losable = losable || can_take(job, t, a, all);
            }
        d.warning("restore-without-retries",
                  "the restore path of " + job.qualified_id(t) + " " +
                      (losable ? "runs only when its optional actor is lost mid-task: "
                               : "can never run: ") +
                      job.qualified_id(t) + " has no retries, so a restorable failure " +
                      (job.correct_block(t) != no_block ? "goes to its correct path" : "fails it") +
                      " (add `retries N`)",
                  job.pos(t));
    }
}

// A choice of more than 64 alternatives gets no exclusive sets
// (docs/semantics.md#3-choice-points-cones-exclusive-sets-equivalent-tasks, detail::analyse): the
// level rule then cannot weigh its alternatives against each other, and it is decided by
// satisfaction alone. Say so where it is written.
void check_wide_choices(const Job& job, Diagnostics& d) {
    constexpr std::size_t widest = 64;
    for (TaskId t = 0; t < job.task_count(); ++t) {
        const FormulaView f = job.precedence(t);
        const FormulaNode* nodes = f.data();
        for (std::uint32_t i = 0; i < f.size(); ++i) { // the subtree's nodes, in order
            const FormulaView node(nodes + i);
            if (node.kind() != FormulaView::Kind::any)
                continue;
            const auto width = static_cast<std::size_t>(std::distance(node.begin(), node.end()));
            if (width > widest)
                d.warning("wide-choice",
                          "a choice of " + std::to_string(width) +
                              " alternatives in the "
                              "precedence of " +
                              job.qualified_id(t) + ": above " + std::to_string(widest) +
                              " the level rule does not weigh them, so which way is taken "
                              "follows from what is done first, not from the operators' levels",
                          job.pos(t));
        }
    }
}

} // namespace

Diagnostics check_job(const Job& job) {
    Diagnostics d;
    if (job.final_task() == no_task)
        return d;
    std::string final_id(job.id(job.final_task()));
    std::vector<TaskId> unreachable = unreachable_tasks(job);
    for (TaskId t : unreachable)
        d.warning("unreachable",
                  "no route from the final task " + final_id + " reaches " +
                      std::string(job.id(t)) + ": it can never be needed",
                  job.pos(t));
    // Relevance by Z3 (one query per task); past this size the check stays linear.
    if (job.top_level_count() <= relevance_limit)
        for (TaskId t : irrelevant_tasks(job))
            if (!std::binary_search(unreachable.begin(), unreachable.end(), t))
                d.warning("irrelevant",
                          std::string(job.id(t)) +
                              " is in no minimal plan: every plan that uses it still works "
                              "without it or without a task only it enables, so it can never "
                              "be useful",
                          job.pos(t));
    check_scenarios(job, d);
    check_recovery(job, d);
    check_unused_restore(job, d);
    check_wide_choices(job, d);
    return d;
}

std::size_t static_error_count(const Job& job, std::chrono::steady_clock::time_point deadline) {
    Diagnostics d;
    if (job.final_task() == no_task)
        return d.error_count();
    // Z3's scenario checks within what is left of the deadline (at most their usual
    // 10 s; past it the fixpoint decides alone, as when Z3 runs out of time)
    unsigned timeout_ms = 10000;
    if (deadline != std::chrono::steady_clock::time_point::max()) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                              deadline - std::chrono::steady_clock::now())
                              .count();
        timeout_ms = static_cast<unsigned>(std::clamp<long long>(left, 1, 10000));
    }
    check_scenarios(job, d, timeout_ms);
    check_recovery(job, d);
    check_unused_restore(job, d);
    check_wide_choices(job, d);
    return d.error_count();
}

} // namespace hrcplan::verify
