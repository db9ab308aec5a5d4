// Properties of the job language and the static checks over generated jobs.
#include "generators.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/print.hpp>
#include <hrcplan/verify/checks.hpp>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <regex>
#include <set>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

// docs/semantics.md#2-scenarios-admissibility-plans, straight from the definition: some set P with
// final in P, every task of P admissible, every precedence satisfied inside P. Exponential.
bool brute_force_feasible(const Job& job, const Scenario& s) {
    const std::size_t n = job.top_level_count();
    RC_PRE(n <= 12u);
    for (std::uint32_t mask = 0; mask < (1u << n); ++mask) {
        if (!(mask >> job.final_task() & 1u))
            continue;
        bool plan = true;
        for (TaskId t = 0; t < n && plan; ++t)
            if (mask >> t & 1u)
                plan = admissible(job, t, s) &&
                       evaluate(job.precedence(t), [&](TaskId u) { return bool(mask >> u & 1u); });
        if (plan)
            return true;
    }
    return false;
}

std::set<TaskId> descendants(const Job& job, TaskId u) {
    std::set<TaskId> out;
    std::vector<TaskId> stack{u};
    while (!stack.empty()) {
        TaskId x = stack.back();
        stack.pop_back();
        for (TaskId d : job.dependents(x))
            if (out.insert(d).second)
                stack.push_back(d);
    }
    return out;
}

bool names(const FormulaSpec& f, const std::string& id) {
    if (f.kind == FormulaSpec::Kind::ref)
        return f.id == id;
    for (const auto& op : f.operands)
        if (names(op, id))
            return true;
    return false;
}

RC_GTEST_PROP(JobProperties, PrintThenParseIsTheIdentity, ()) {
    GeneratedJob g = *gen_job();
    std::string text = print(g.job);
    ParseResult r = parse_job(text);
    RC_ASSERT(r.job.has_value());
    RC_ASSERT(*r.job == g.job);
    RC_ASSERT(print(*r.job) == text);
}

RC_GTEST_PROP(JobProperties, AGeneratedAcyclicJobHasNoError, ()) {
    GenOptions o;
    o.feasible = true;
    GeneratedJob g = *gen_job(o);
    ParseResult r = parse_job(print(g.job));
    RC_ASSERT(r.job.has_value());
    RC_ASSERT(!r.diagnostics.has_errors());
    Diagnostics d = verify::check_job(*r.job);
    for (const auto& x : d.items())
        RC_ASSERT(x.severity != Severity::error);
}

RC_GTEST_PROP(JobProperties, OneBackEdgeGivesExactlyOneCycleErrorNamingIt, ()) {
    GeneratedJob g = *gen_job();
    const Job& job = g.job;
    // pick u and a task v that depends on u, possibly through others (or u itself)
    std::vector<std::pair<TaskId, TaskId>> pairs;
    for (TaskId u = 0; u < job.top_level_count(); ++u) {
        pairs.emplace_back(u, u);
        for (TaskId v : descendants(job, u))
            pairs.emplace_back(u, v);
    }
    auto [u, v] = *rc::gen::elementOf(pairs);
    JobSpec spec = g.spec;
    // top-level ids are unique and in definition order, so TaskId indexes spec.tasks
    TaskSpec& tu = spec.tasks[u];
    std::string vid(job.id(v));
    tu.after = tu.after ? (*tu.after & FormulaSpec::ref(vid)) : FormulaSpec::ref(vid);
    Diagnostics d;
    auto built = build_job(spec, d);
    RC_ASSERT(!built.has_value());
    RC_ASSERT(d.error_count() == 1u);
    const Diagnostic& e =
        d.items().front().severity == Severity::error ? d.items().front() : d.items().back();
    RC_ASSERT(e.code == std::string("cycle"));
    // "precedence cycle: A after B after ... after A": each step is a real dependency
    const std::string prefix = "precedence cycle: ";
    RC_ASSERT(e.message.rfind(prefix, 0) == 0u);
    std::vector<std::string> ids;
    std::string rest = e.message.substr(prefix.size());
    for (std::size_t at = 0;;) {
        std::size_t next = rest.find(" after ", at);
        ids.push_back(rest.substr(at, next == std::string::npos ? std::string::npos : next - at));
        if (next == std::string::npos)
            break;
        at = next + 7;
    }
    RC_ASSERT(ids.size() >= 2u);
    RC_ASSERT(ids.front() == ids.back());
    auto spec_of = [&](const std::string& id) -> const TaskSpec& {
        for (const auto& t : spec.tasks)
            if (t.id == id)
                return t;
        RC_FAIL("cycle names an unknown task " + id);
    };
    for (std::size_t i = 0; i + 1 < ids.size(); ++i) {
        const TaskSpec& t = spec_of(ids[i]);
        RC_ASSERT(t.after.has_value());
        RC_ASSERT(names(*t.after, ids[i + 1]));
    }
    std::set<std::string> on_cycle(ids.begin(), ids.end());
    RC_ASSERT(on_cycle.count(std::string(job.id(u))) == 1u);
    RC_ASSERT(on_cycle.count(vid) == 1u);
}

RC_GTEST_PROP(JobProperties,
              RemovingTheOnlyActorOfATaskMakesExactlyTheScenariosThatNeedItInfeasible, ()) {
    GenOptions o;
    o.max_tasks = 10;
    o.recovery = false;
    GeneratedJob g = *gen_job(o);
    // an actor named by some task: the only one able to do it
    std::vector<std::string> named;
    for (const auto& t : g.spec.tasks)
        if (!t.who.any)
            named.push_back(t.who.actor);
    RC_PRE(!named.empty());
    std::string actor = *rc::gen::elementOf(named);
    JobSpec spec = g.spec;
    for (auto& a : spec.actors)
        if (a.name == actor)
            a.optional = true; // the space now has the scenarios without it
    Diagnostics d;
    auto job = build_job(spec, d);
    RC_ASSERT(job.has_value());
    auto classes = verify::infeasible_scenarios(*job);
    for (const Scenario& s : scenario_space(*job)) {
        bool brute = brute_force_feasible(*job, s);
        RC_ASSERT(verify::feasible(*job, s) == brute);
        bool in_class = false;
        for (const auto& c : classes)
            in_class = in_class || dominated_by(*job, s, c.scenario);
        RC_ASSERT(in_class == !brute);
        if (s.present[*job->find_actor(actor)]) { // with the actor: as before the change
            RC_ASSERT(verify::feasible(g.job, s) == brute);
        }
    }
}

RC_GTEST_PROP(JobProperties, FeasibilityIsMonotoneInActorsAndLevels, ()) {
    GenOptions o;
    o.max_tasks = 20;
    GeneratedJob g = *gen_job(o);
    auto space = scenario_space(g.job);
    for (const auto& a : space)
        for (const auto& b : space)
            if (dominated_by(g.job, a, b) && verify::feasible(g.job, a))
                RC_ASSERT(verify::feasible(g.job, b));
}

RC_GTEST_PROP(JobProperties, CheckNeverThrowsOnMutatedText, ()) {
    GeneratedJob g = *gen_job();
    std::string text = print(g.job);
    int edits = *rc::gen::inRange(1, 5);
    for (int i = 0; i < edits && !text.empty(); ++i) {
        auto at = *rc::gen::inRange<std::size_t>(0, text.size());
        switch (*rc::gen::inRange(0, 3)) {
        case 0:
            text.erase(at, 1);
            break;
        case 1:
            text.insert(at, 1, *rc::gen::elementOf(std::string("(){}&|\"#\n xT1")));
            break;
        default:
            text[at] = *rc::gen::elementOf(std::string("(){}&|\"#\n xT1"));
        }
    }
    ParseResult r = parse_job(text);
    RC_ASSERT(r.job.has_value() != r.diagnostics.has_errors());
    for (const auto& x : r.diagnostics.items())
        if (x.severity == Severity::error)
            RC_ASSERT(x.pos.known());
}

} // namespace
