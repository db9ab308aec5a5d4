// Minimal failure sets (issue 11, 8) against brute force on small generated
// jobs: for every multiset of at most K atoms, a plain depth-first search of
// every run that fails only with atoms of that multiset says whether some run
// ends blocked; the minimal blocking multisets are exactly what
// minimal_failure_sets finds.
#include "generators.hpp"

#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/failure_sets.hpp>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <set>

namespace {

using namespace hrcplan;
using namespace hrcplan::testing;
using verify::FailureAtom;
using Atoms = std::vector<FailureAtom>;

// Does some run from s, failing only with atoms taken from `budget`, end blocked?
bool some_run_blocks(const State& s, Atoms budget) {
    const Job& job = s.job();
    std::vector<NodeId> running;
    for (ActorId a = 0; a < job.actor_count(); ++a)
        if (s.busy_with(a) != no_node)
            running.push_back(s.busy_with(a));
    if (running.empty())
        return !finished(s);
    auto then = [&](const Event& e, const Atoms& left) {
        auto next = observe(s, e);
        return next.ok() && some_run_blocks(schedule(next.value()).state, left);
    };
    auto without = [&](const FailureAtom& a) -> std::optional<Atoms> {
        auto it = std::find(budget.begin(), budget.end(), a);
        if (it == budget.end())
            return std::nullopt;
        Atoms left = budget;
        left.erase(left.begin() + (it - budget.begin()));
        return left;
    };
    for (NodeId x : running) {
        std::string n(node_name(s, x));
        if (then(Succeeded{n}, budget))
            return true;
        for (auto [kind, fk] :
             {std::pair{FailureAtom::Kind::restorable, FailureKind::restorable},
              std::pair{FailureAtom::Kind::non_restorable, FailureKind::non_restorable}})
            if (auto left = without(FailureAtom{origin(s, x), no_actor, kind});
                left && then(Failed{n, fk}, *left))
                return true;
        // without retries, a restorable failure is the same as a non-restorable one
        if (job.retries(origin(s, x)) == 0)
            if (auto left =
                    without(FailureAtom{origin(s, x), no_actor, FailureAtom::Kind::non_restorable});
                left && then(Failed{n, FailureKind::restorable}, *left))
                return true;
    }
    for (ActorId a = 0; a < job.actor_count(); ++a)
        if (job.actor(a).optional && s.scenario().present[a])
            if (auto left = without(FailureAtom{no_task, a, FailureAtom::Kind::loss});
                left && then(ActorLost{job.actor(a).name}, *left))
                return true;
    return false;
}

RC_GTEST_PROP(FailureSets, AreTheMinimalBlockingMultisetsThatBruteForceFinds, ()) {
    GenOptions o;
    o.max_tasks = 4;
    o.feasible = true;
    o.recovery = true;
    o.recovery_every = 2;
    o.block_shapes = true;
    GeneratedJob g = *gen_job(o);
    auto space = scenario_space(g.job, 4);
    RC_PRE(!space.empty());
    const Scenario s = *rc::gen::elementOf(space);
    const int K = 2;
    verify::ExploreOptions eo;
    eo.max_failures = K;
    auto found = verify::minimal_failure_sets(g.job, s, eo);
    RC_ASSERT(found.complete);
    RC_PRE(!found.nominal_blocks);
    // every atom the job can have
    Atoms atoms;
    for (TaskId t = 0; t < g.job.task_count(); ++t)
        for (auto k : {FailureAtom::Kind::restorable, FailureAtom::Kind::non_restorable})
            if (k == FailureAtom::Kind::non_restorable || g.job.retries(t) > 0) // see FailureAtom
                atoms.push_back(FailureAtom{t, no_actor, k});
    for (ActorId a = 0; a < g.job.actor_count(); ++a)
        if (g.job.actor(a).optional && s.present[a])
            atoms.push_back(FailureAtom{no_task, a, FailureAtom::Kind::loss});
    std::vector<Atoms> candidates;
    for (std::size_t i = 0; i < atoms.size(); ++i) {
        candidates.push_back({atoms[i]});
        for (std::size_t j = i; j < atoms.size(); ++j)
            candidates.push_back({atoms[i], atoms[j]});
    }
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const Atoms& a, const Atoms& b) { return a.size() < b.size(); });
    StartOptions so;
    so.max_failures = K;
    const State first = schedule(start(g.job, s, so).value()).state;
    std::set<Atoms> minimal;
    for (const Atoms& c : candidates) {
        bool holds_smaller = false;
        for (const Atoms& m : minimal)
            holds_smaller = holds_smaller || std::includes(c.begin(), c.end(), m.begin(), m.end());
        if (!holds_smaller && some_run_blocks(first, c))
            minimal.insert(c);
    }
    std::set<Atoms> got;
    for (const auto& set : found.sets)
        got.insert(set.atoms);
    RC_TAG(minimal.empty() ? "no failure set" : "failure sets");
    RC_CLASSIFY(
        std::any_of(minimal.begin(), minimal.end(), [](const Atoms& a) { return a.size() == 2; }),
        "a set of two");
    RC_ASSERT(got == minimal);
}

} // namespace
