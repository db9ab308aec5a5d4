// hrcplan replay's two checkers, the core's and Z3's, on generated schedules: the
// online scheduler's own runs are valid for both, and every mutation of them is
// judged the same by both, naming the same rules.
#include "generators.hpp"

#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/replay.hpp>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <map>

namespace {

using namespace hrcplan;
using namespace hrcplan::testing;
using verify::Rule;
using verify::TraceEntry;

// The nominal run of the online scheduler as a trace.
std::vector<TraceEntry> online_trace(const Job& job, const Scenario& s) {
    auto sim = simulate(job, s, {});
    RC_ASSERT(sim.ok());
    std::map<std::string, TraceEntry> open;
    std::vector<TraceEntry> trace;
    for (const auto& e : sim.value().events) {
        if (e.kind == "start")
            open[e.task] = {*job.find(e.task), *job.find_actor(e.actor), e.time, 0,
                            trace.size() + 1};
        if (e.kind == "succeeded") {
            TraceEntry t = open.at(e.task);
            t.end = e.time;
            trace.push_back(t);
        }
    }
    return trace;
}

std::vector<std::pair<Rule, std::vector<TaskId>>> rules(const verify::TraceVerdict& v) {
    std::vector<std::pair<Rule, std::vector<TaskId>>> r;
    for (const auto& x : v.violations)
        r.emplace_back(x.rule, x.tasks);
    return r;
}

bool has(const verify::TraceVerdict& v, Rule r) {
    return std::any_of(v.violations.begin(), v.violations.end(),
                       [&](const auto& x) { return x.rule == r; });
}

struct Case {
    GeneratedJob g;
    Scenario s;
    std::vector<TraceEntry> trace;
};

Case feasible_case(bool tree) {
    GenOptions o;
    o.max_tasks = 14;
    o.feasible = true;
    o.recovery = false;
    o.tree = tree;
    Case c{*gen_job(o), {}, {}};
    auto space = scenario_space(c.g.job, 64);
    std::vector<Scenario> feasible;
    for (const auto& s : space)
        if (verify::feasible(c.g.job, s))
            feasible.push_back(s);
    RC_PRE(!feasible.empty());
    c.s = *rc::gen::elementOf(feasible);
    c.trace = online_trace(c.g.job, c.s);
    return c;
}

RC_GTEST_PROP(Replay, TheOnlineSchedulersRunsAreValidForBothCheckers, ()) {
    Case c = feasible_case(true);
    auto direct = verify::check_trace(c.g.job, c.s, c.trace);
    auto z3 = verify::z3_check_trace(c.g.job, c.s, c.trace);
    RC_ASSERT(rules(direct) == rules(z3));
    // a run of the core in its own scenario breaks no rule, alternatives included (tree jobs: I1b)
    if (!direct.valid())
        RC_FAIL(direct.first()->message);
}

RC_GTEST_PROP(Replay, OnJobsWithSharedTasksOnlyTheAlternativesRuleCanFlagARun, ()) {
    Case c = feasible_case(false);
    auto direct = verify::check_trace(c.g.job, c.s, c.trace);
    RC_ASSERT(rules(direct) == rules(verify::z3_check_trace(c.g.job, c.s, c.trace)));
    for (const auto& v : direct.violations)
        if (v.rule != Rule::alternatives)
            RC_FAIL(v.message);
}

enum class Mutation {
    overlap,
    shift_earlier,
    other_actor,
    drop_task,
    drop_final,
    stretch,
    poorer_scenario,
    add_task
};

RC_GTEST_PROP(Replay, BothCheckersJudgeEveryMutationAlike, ()) {
    Case c = feasible_case(*rc::gen::arbitrary<bool>());
    const Job& job = c.g.job;
    RC_PRE(!c.trace.empty());
    auto m = *rc::gen::element(Mutation::overlap, Mutation::shift_earlier, Mutation::other_actor,
                               Mutation::drop_task, Mutation::drop_final, Mutation::stretch,
                               Mutation::poorer_scenario, Mutation::add_task);
    std::size_t k = *rc::gen::inRange<std::size_t>(0, c.trace.size());
    std::optional<Rule> must; // a rule the mutation cannot fail to break
    switch (m) {
    case Mutation::overlap: {
        // start at the same time as another task (its actor and resources may clash)
        std::size_t j = *rc::gen::inRange<std::size_t>(0, c.trace.size());
        double d = c.trace[k].end - c.trace[k].start;
        c.trace[k].start = c.trace[j].start;
        c.trace[k].end = c.trace[j].start + d;
        break;
    }
    case Mutation::shift_earlier: {
        double by = std::min(c.trace[k].start, static_cast<double>(*rc::gen::inRange(1, 4)));
        c.trace[k].start -= by;
        c.trace[k].end -= by;
        break;
    }
    case Mutation::other_actor:
        c.trace[k].actor =
            static_cast<ActorId>(*rc::gen::inRange<std::size_t>(0, job.actor_count()));
        break;
    case Mutation::drop_task:
        c.trace.erase(c.trace.begin() + static_cast<std::ptrdiff_t>(k));
        break;
    case Mutation::drop_final:
        std::erase_if(c.trace, [&](const TraceEntry& e) { return e.task == job.final_task(); });
        must = Rule::final_missing;
        break;
    case Mutation::stretch:
        c.trace[k].end += 0.5;
        must = Rule::duration;
        break;
    case Mutation::poorer_scenario: {
        ActorId a = static_cast<ActorId>(*rc::gen::inRange<std::size_t>(0, job.actor_count()));
        if (*rc::gen::arbitrary<bool>())
            c.s.present[a] = false;
        else
            c.s.level[a] = std::max(1, c.s.level[a] - 1);
        break;
    }
    case Mutation::add_task: {
        // a task the run did not do, somewhere in time, on some actor
        std::vector<TaskId> missing;
        for (TaskId t = 0; t < job.top_level_count(); ++t)
            if (std::none_of(c.trace.begin(), c.trace.end(),
                             [&](const TraceEntry& e) { return e.task == t; }))
                missing.push_back(t);
        RC_PRE(!missing.empty());
        TaskId t = *rc::gen::elementOf(missing);
        double at = *rc::gen::inRange(0, 30);
        c.trace.push_back(
            {t, static_cast<ActorId>(*rc::gen::inRange<std::size_t>(0, job.actor_count())), at,
             at + job.duration(t), 0});
        break;
    }
    }
    auto direct = verify::check_trace(job, c.s, c.trace);
    auto z3 = verify::z3_check_trace(job, c.s, c.trace);
    RC_TAG(std::string(direct.valid() ? "still valid" : verify::to_string(direct.first()->rule)));
    RC_ASSERT(rules(direct) == rules(z3));
    if (!direct.valid())
        RC_ASSERT(direct.first()->message == z3.first()->message);
    if (must)
        RC_ASSERT(has(direct, *must));
}

} // namespace
