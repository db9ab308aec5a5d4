// The Z3 encoding against the fixpoint check and against brute force.
#include "generators.hpp"

#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/relevance.hpp>
#include <hrcplan/verify/replay.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <limits>

namespace {

using namespace hrcplan;
using namespace hrcplan::testing;

RC_GTEST_PROP(Z3Encoding, FeasibilityAgreesWithTheFixpointInEveryScenario, ()) {
    GenOptions o;
    o.max_tasks = 15;
    GeneratedJob g = *gen_job(o);
    auto space = scenario_space(g.job, 64);
    // the richest and the poorest scenario, and two drawn at random
    std::vector<Scenario> picked{space.front(), space.back(), *rc::gen::elementOf(space), *rc::gen::elementOf(space)};
    for (const Scenario& s : picked) {
        verify::ScheduleResult r = verify::z3_schedule(g.job, s);
        RC_ASSERT(!r.timed_out);
        RC_ASSERT(r.feasible == verify::feasible(g.job, s));
        if (!r.feasible)
            RC_ASSERT(!r.why.empty());
    }
}

// What `hrcplan check` runs: every scenario judged by both, and each witness a
// schedule the direct trace checker accepts in its scenario.
RC_GTEST_PROP(Z3Encoding, EveryScenarioVerdictAgreesAndEveryWitnessIsAValidSchedule, ()) {
    GenOptions o;
    o.max_tasks = 12;
    GeneratedJob g = *gen_job(o);
    RC_PRE(scenario_space_size(g.job) <= 16);
    auto verdicts = verify::scenario_verdicts(g.job);
    RC_ASSERT(verdicts.size() == scenario_space_size(g.job));
    for (const auto& v : verdicts) {
        RC_ASSERT(!v.timed_out);
        RC_ASSERT(v.z3 == v.fixpoint);
        if (!v.z3) {
            RC_ASSERT(!v.why.empty());
            continue;
        }
        std::vector<verify::TraceEntry> trace;
        for (std::size_t k = 0; k < v.witness.size(); ++k)
            trace.push_back({v.witness[k].first, v.witness[k].second, v.start[k],
                             v.start[k] + g.job.duration(v.witness[k].first), k + 1});
        auto verdict = verify::check_trace(g.job, v.scenario, trace);
        // a witness may work on two alternatives (Z3 is not asked for minimal plans); nothing else
        for (const auto& x : verdict.violations)
            if (x.rule != verify::Rule::alternatives)
                RC_FAIL(x.message);
    }
}

// The minimum makespan by brute force: every plan, every order of its tasks and
// every choice of actors, scheduled by the serial schedule generation scheme
// (each task at the earliest time its precedence, actor and resources allow),
// whose schedules include an optimal one for the makespan.
double brute_force_makespan(const Job& job, const Scenario& s) {
    const std::size_t n = job.top_level_count();
    double best = std::numeric_limits<double>::infinity();
    for (std::uint32_t plan = 0; plan < (1u << n); ++plan) {
        if (!(plan >> job.final_task() & 1u))
            continue;
        std::vector<TaskId> tasks;
        bool ok = true;
        for (TaskId t = 0; t < n && ok; ++t)
            if (plan >> t & 1u) {
                tasks.push_back(t);
                ok = admissible(job, t, s) &&
                     evaluate(job.precedence(t), [&](TaskId u) { return bool(plan >> u & 1u); });
            }
        if (!ok)
            continue;
        std::vector<std::vector<ActorId>> candidates(n);
        for (TaskId t : tasks)
            for (ActorId a = 0; a < job.actor_count(); ++a)
                if (can_take(job, t, a, s))
                    candidates[t].push_back(a);
        std::sort(tasks.begin(), tasks.end());
        do {
            // every assignment of actors, as a mixed-radix counter
            std::vector<std::size_t> pick(tasks.size(), 0);
            for (;;) {
                std::vector<double> end(n, std::numeric_limits<double>::infinity());
                struct Interval {
                    double from, to;
                    ActorId actor;
                    TaskId task;
                };
                std::vector<Interval> busy;
                double makespan = 0;
                bool valid = true;
                for (std::size_t k = 0; k < tasks.size() && valid; ++k) {
                    TaskId t = tasks[k];
                    ActorId a = candidates[t][pick[k]];
                    // earliest time the precedence holds on what ended: max over &, min over |
                    std::function<double(FormulaView)> ready = [&](FormulaView f) -> double {
                        switch (f.kind()) {
                        case FormulaView::Kind::truth:
                            return 0;
                        case FormulaView::Kind::ref:
                            return (plan >> f.task() & 1u) ? end[f.task()] : std::numeric_limits<double>::infinity();
                        case FormulaView::Kind::all: {
                            double m = 0;
                            for (FormulaView op : f)
                                m = std::max(m, ready(op));
                            return m;
                        }
                        case FormulaView::Kind::any: {
                            double m = std::numeric_limits<double>::infinity();
                            for (FormulaView op : f)
                                m = std::min(m, ready(op));
                            return m;
                        }
                        }
                        return 0;
                    };
                    double at = ready(job.precedence(t));
                    if (at == std::numeric_limits<double>::infinity()) {
                        valid = false;
                        break;
                    }
                    double d = job.duration(t);
                    auto clashes = [&](double from) {
                        for (const auto& iv : busy) {
                            bool overlap = from < iv.to && iv.from < from + d;
                            if (!overlap)
                                continue;
                            if (iv.actor == a)
                                return true;
                            for (ResourceId r : job.resources(t)) {
                                auto ru = job.resources(iv.task);
                                if (std::find(ru.begin(), ru.end(), r) != ru.end())
                                    return true;
                            }
                        }
                        return false;
                    };
                    // the earliest start is `at` or the end of some busy interval
                    std::vector<double> starts{at};
                    for (const auto& iv : busy)
                        if (iv.to > at)
                            starts.push_back(iv.to);
                    std::sort(starts.begin(), starts.end());
                    double chosen = -1;
                    for (double from : starts)
                        if (!clashes(from)) {
                            chosen = from;
                            break;
                        }
                    end[t] = chosen + d;
                    busy.push_back({chosen, chosen + d, a, t});
                    makespan = std::max(makespan, chosen + d);
                }
                if (valid)
                    best = std::min(best, makespan);
                std::size_t k = 0;
                while (k < pick.size() && ++pick[k] == candidates[tasks[k]].size())
                    pick[k++] = 0;
                if (k == pick.size())
                    break;
            }
        } while (std::next_permutation(tasks.begin(), tasks.end()));
    }
    return best;
}

RC_GTEST_PROP(Z3Encoding, MinimumMakespanEqualsBruteForce, ()) {
    GenOptions o;
    o.max_tasks = 5;
    o.recovery = false;
    o.feasible = true;
    GeneratedJob g = *gen_job(o);
    RC_PRE(g.job.top_level_count() <= 6u);
    Scenario s = *rc::gen::elementOf(scenario_space(g.job, 64));
    verify::ScheduleOptions opt;
    opt.optimal = true;
    verify::ScheduleResult r = verify::z3_schedule(g.job, s, opt);
    double brute = brute_force_makespan(g.job, s);
    RC_ASSERT(r.feasible == (brute != std::numeric_limits<double>::infinity()));
    if (r.feasible) {
        RC_ASSERT(r.proven_optimal);
        RC_ASSERT(std::abs(r.makespan - brute) < 1e-9);
    }
}

} // namespace

namespace {

// A task is relevant iff some minimal plan holds it: every plan, and for each
// every proper subset, straight from SEMANTICS.md section 2.
std::vector<TaskId> brute_force_irrelevant(const Job& job) {
    const std::size_t n = job.top_level_count();
    auto is_plan = [&](std::uint32_t m) {
        if (!(m >> job.final_task() & 1u))
            return false;
        for (TaskId t = 0; t < n; ++t)
            if ((m >> t & 1u) && !evaluate(job.precedence(t), [&](TaskId u) { return bool(m >> u & 1u); }))
                return false;
        return true;
    };
    std::uint32_t relevant = 0;
    for (std::uint32_t p = 0; p < (1u << n); ++p) {
        if (!is_plan(p))
            continue;
        bool minimal = true;
        for (std::uint32_t q = (p - 1) & p; minimal; q = (q - 1) & p) {
            if (is_plan(q))
                minimal = false;
            if (q == 0)
                break;
        }
        if (minimal)
            relevant |= p;
    }
    std::vector<TaskId> out;
    for (TaskId t = 0; t < n; ++t)
        if (!(relevant >> t & 1u))
            out.push_back(t);
    return out;
}

RC_GTEST_PROP(Z3Encoding, RelevanceEqualsBruteForceOverMinimalPlans, ()) {
    GenOptions o;
    o.max_tasks = 10;
    o.recovery = false;
    GeneratedJob g = *gen_job(o);
    RC_ASSERT(verify::irrelevant_tasks(g.job) == brute_force_irrelevant(g.job));
}

} // namespace
