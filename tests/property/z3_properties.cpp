// The Z3 encoding against the fixpoint check and against brute force.
#include "brute_force.hpp"
#include "generators.hpp"

#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/relevance.hpp>
#include <hrcplan/verify/replay.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <sstream>

#include <hrcplan/parse.hpp>

namespace {

using namespace hrcplan;
using namespace hrcplan::testing;

// What `hrcplan check` runs: every scenario judged by both, and each witness a
// schedule the direct trace checker accepts in its scenario.
RC_GTEST_PROP(Z3Encoding, EveryScenarioVerdictAgreesAndEveryWitnessIsAValidSchedule, ()) {
    GenOptions o;
    o.max_tasks = 15;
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

// Issue 12: check's Boolean question (is there a plan?) answers as the fixpoint
// does, for the final task in every scenario and, with another task made final,
// for that task's achievability (achievable_tasks).
RC_GTEST_PROP(Z3Encoding, TheBooleanVerdictEqualsTheFixpointForEveryScenarioAndTask, ()) {
    GenOptions o;
    o.max_tasks = 40;
    GeneratedJob g = *gen_job(o);
    RC_PRE(scenario_space_size(g.job) <= 64);
    auto verdicts = verify::scenario_verdicts(g.job);
    RC_ASSERT(verdicts.size() == scenario_space_size(g.job));
    for (const auto& v : verdicts) {
        RC_ASSERT(!v.timed_out);
        RC_ASSERT(v.z3 == verify::feasible(g.job, v.scenario));
    }
    // another top-level task as the final one: a plan for it exists iff it is achievable
    const auto t = *rc::gen::inRange<std::size_t>(0, g.job.top_level_count());
    JobSpec spec = g.spec;
    for (std::size_t i = 0; i < spec.tasks.size(); ++i)
        spec.tasks[i].final = i == t;
    Diagnostics d;
    auto other = build_job(spec, d);
    RC_ASSERT(other.has_value());
    auto again = verify::scenario_verdicts(*other);
    RC_ASSERT(again.size() == verdicts.size());
    for (const auto& v : again) {
        RC_ASSERT(!v.timed_out);
        RC_ASSERT(v.z3 == bool(verify::achievable_tasks(g.job, v.scenario)[t]));
    }
}

// ... and as the timed encoding (z3_schedule, which schedule keeps) does on small
// jobs: time and one-at-a-time add nothing to whether a plan exists.
RC_GTEST_PROP(Z3Encoding, TheBooleanVerdictEqualsTheTimedEncodingsOnSmallJobs, ()) {
    GenOptions o;
    o.max_tasks = 7;
    GeneratedJob g = *gen_job(o);
    RC_PRE(scenario_space_size(g.job) <= 8);
    auto verdicts = verify::scenario_verdicts(g.job);
    RC_ASSERT(!verdicts.empty());
    // one scenario a job: a Z3 context each is the cost
    const auto& v = *rc::gen::elementOf(verdicts);
    verify::ScheduleOptions plain;
    plain.minimize_core = false; // the verdict only
    auto timed = verify::z3_schedule(g.job, v.scenario, plain);
    RC_ASSERT(!v.timed_out);
    RC_ASSERT(!timed.timed_out);
    RC_ASSERT(v.z3 == timed.feasible);
}

RC_GTEST_PROP(Z3Encoding, MinimumMakespanEqualsBruteForce, ()) {
    GenOptions o;
    o.max_tasks = 9;
    o.recovery = false;
    o.feasible = true;
    GeneratedJob g = *gen_job(o);
    RC_PRE(g.job.top_level_count() <= 10u);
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

// Issue 24: every schedule `hrcplan schedule` prints is one `replay` accepts, by
// both of its checkers: no alternative beside the one used, no work that no
// route from the final task needs; and dropping that work never costs time.
RC_GTEST_PROP(Z3Encoding, EveryScheduleIsOneBothReplayCheckersAccept, ()) {
    GenOptions o;
    o.max_tasks = 12;
    o.recovery = false;
    o.feasible = true;
    o.tree = *rc::gen::arbitrary<bool>();
    GeneratedJob g = *gen_job(o);
    Scenario s = *rc::gen::elementOf(scenario_space(g.job, 64));
    verify::ScheduleOptions opt;
    opt.optimal = *rc::gen::arbitrary<bool>();
    verify::ScheduleResult r = verify::z3_schedule(g.job, s, opt);
    RC_PRE(r.feasible);
    std::vector<verify::TraceEntry> trace;
    for (const auto& t : r.schedule)
        trace.push_back({t.task, t.actor, t.start, t.end, trace.size() + 1});
    auto direct = verify::check_trace(g.job, s, trace);
    auto z3 = verify::z3_check_trace(g.job, s, trace);
    if (!direct.valid())
        RC_FAIL(direct.first()->message);
    if (!z3.valid())
        RC_FAIL(z3.first()->message);
    if (opt.optimal && g.job.top_level_count() <= 9u) // brute force is exponential
        RC_ASSERT(std::abs(r.makespan - brute_force_makespan(g.job, s)) < 1e-9);
}

} // namespace

namespace {

// A task is relevant iff some minimal plan holds it: every plan, and for each
// every proper subset, straight from docs/semantics.md#2-scenarios-admissibility-plans.
std::vector<TaskId> brute_force_irrelevant(const Job& job) {
    const std::size_t n = job.top_level_count();
    auto is_plan = [&](std::uint32_t m) {
        if (!(m >> job.final_task() & 1u))
            return false;
        for (TaskId t = 0; t < n; ++t)
            if ((m >> t & 1u) &&
                !evaluate(job.precedence(t), [&](TaskId u) { return bool(m >> u & 1u); }))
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

namespace {

// The acceptance: `hrcplan schedule models/casing-assembly.job --level 2
// --optimal` prints 21; exhaustive search confirms it, and every other scenario's.
TEST(Z3Encoding, CasingOptimalMakespansEqualBruteForceInEveryScenario) {
    std::ifstream in(std::string(HRCPLAN_SOURCE_DIR) + "/models/casing-assembly.job");
    std::stringstream text;
    text << in.rdbuf();
    auto parsed = parse_job(text.str());
    ASSERT_TRUE(parsed.job);
    const Job& job = *parsed.job;
    int checked = 0;
    for (const Scenario& s : scenario_space(job)) {
        verify::ScheduleOptions o;
        o.optimal = true;
        auto r = verify::z3_schedule(job, s, o);
        ASSERT_TRUE(r.feasible);
        EXPECT_TRUE(r.proven_optimal);
        EXPECT_DOUBLE_EQ(r.makespan, brute_force_makespan(job, s)) << describe(job, s);
        if (s == full_scenario(job))
            EXPECT_DOUBLE_EQ(r.makespan, 21); // what the CLI test sees printed
        ++checked;
    }
    EXPECT_EQ(checked, 4);
}

} // namespace
