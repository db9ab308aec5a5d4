// The invariants of docs/semantics.md#11-invariants-i1-i7 as RapidCheck properties over
// generated jobs, scenarios and event sequences (any interleaving of completions,
// failures, actor loss and return, level changes and bad events). Each invariant
// is its own named property; every start is checked on its exact pre-state
// (schedule_step) against the slow reference of reference.hpp.
#include "invariant_harness.hpp"

#include <hrcplan/scheduler.hpp>

#include <algorithm>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>
#include <set>

namespace {

using namespace hrcplan::testing::invariants;

// Each invariant below runs as a RapidCheck property inside a gtest TEST
// (coverage.hpp): it fails when its interesting case occurred in fewer than 10%
// of its runs.
TEST(SchedulerInvariants, I1_NoTwoEquivalentPathsActive) {
    check_covering("I1_NoTwoEquivalentPathsActive",
                   "a start decided a choice between achievable ways", [] {
                       GeneratedJob g = small_job();
                       Checks c;
                       c.i1 = true;
                       return drive(g.job, gen_scenario(g.job), c).cover.real_choice_decided;
                   });
}

RC_GTEST_PROP(SchedulerInvariants, I1_WithoutSharingOrFailuresTheDoneSetIsAMinimalPlan, ()) {
    GenOptions o;
    o.max_tasks = 11;
    o.feasible = true;
    o.tree = true;
    o.recovery = false;
    GeneratedJob g = *gen_job(o);
    Checks c;
    c.failures = false;
    c.losses = false;
    Outcome out = drive(g.job, gen_scenario(g.job), c);
    const State& s = out.state;
    RC_ASSERT(finished(s));
    const std::size_t n = g.job.top_level_count();
    std::uint32_t done_mask = 0;
    for (TaskId t = 0; t < n; ++t)
        if (s.status(t) == Status::done)
            done_mask |= 1u << t;
    auto is_plan = [&](std::uint32_t m) {
        if (!(m >> g.job.final_task() & 1u))
            return false;
        for (TaskId t = 0; t < n; ++t)
            if (m >> t & 1u)
                if (!evaluate(g.job.precedence(t), [&](TaskId u) { return bool(m >> u & 1u); }))
                    return false;
        return true;
    };
    RC_ASSERT(is_plan(done_mask));
    for (std::uint32_t sub = (done_mask - 1) & done_mask; sub != done_mask;
         sub = (sub - 1) & done_mask) {
        RC_ASSERT(!is_plan(sub));
        if (sub == 0)
            break;
    }
}

TEST(SchedulerInvariants, I2_RecoveryKeepsTheFinalTaskReachable) {
    check_covering("I2_RecoveryKeepsTheFinalTaskReachable",
                   "a recovery applied with the final task reachable", [] {
                       GeneratedJob g = small_job();
                       Checks c;
                       c.i2 = true;
                       c.failure_actions =
                           6; // failures where recovery applies are what I2 is about
                       return drive(g.job, gen_scenario(g.job), c).cover.recovered_reachable;
                   });
}

TEST(SchedulerInvariants, I3_ProgressNoDeadlock) {
    check_covering("I3_ProgressNoDeadlock", "the final task unreachable or a choice re-opened", [] {
        GeneratedJob g = small_job();
        Checks c;
        c.i3 = true;
        return drive(g.job, gen_scenario(g.job), c).cover.unreachable_or_reopened;
    });
}

TEST(SchedulerInvariants, I4_Safety) {
    check_covering("I4_Safety", "a ready task waited for a held resource", [] {
        GeneratedJob g = small_job();
        Checks c;
        c.i4 = true;
        Outcome out = drive(g.job, gen_scenario(g.job), c);
        // what the runs covered, printed by RapidCheck
        RC_CLASSIFY(finished(out.state), "finished");
        RC_CLASSIFY(!finished(out.state), "blocked or cut off");
        RC_CLASSIFY(out.state.node_count() > g.job.top_level_count(),
                    "a recovery path was inserted");
        RC_CLASSIFY(out.ops.size() > 20, "more than 20 operations");
        RC_CLASSIFY(g.job.top_level_count() > 10, "more than 10 tasks");
        return out.cover.resource_wait;
    });
}

TEST(SchedulerInvariants, I5_LevelRule) {
    check_covering("I5_LevelRule", "the level rule held a ready task back from a free human", [] {
        GeneratedJob g = small_job();
        Checks c;
        c.i5 = true;
        Scenario sc = gen_scenario(g.job);
        int humans = 0;
        for (ActorId h : g.job.humans())
            humans += sc.present[h] ? 1 : 0;
        RC_TAG(humans >= 2 ? "several humans" : "one human");
        return drive(g.job, sc, c).cover.level_bites;
    });
}

TEST(SchedulerInvariants, I6_TerminationWithTheFailureBound) {
    check_covering(
        "I6_TerminationWithTheFailureBound",
        "the run ended blocked or the bound stopped a recovery", [] {
            GeneratedJob g = small_job();
            Checks c;
            c.losses = false; // loss and return may alternate forever; failures are bounded
            Outcome out = drive(g.job, gen_scenario(g.job), c, 2000);
            RC_ASSERT(out.ended);
            RC_CLASSIFY(finished(out.state), "finished");
            if (!finished(out.state)) {
                auto why = blocked(out.state);
                RC_ASSERT(why.has_value());
                RC_ASSERT(!why->empty());
                RC_ASSERT(why->find("deadlock") == std::string::npos);
                RC_CLASSIFY(why->find(" failed") != std::string::npos, "blocked by a failed task");
                RC_CLASSIFY(why->find(" needs ") != std::string::npos,
                            "blocked by an inadmissible task");
            }
            return out.cover.bound_or_blocked;
        });
}

TEST(SchedulerReference, CoreAgreesWithTheReferenceAtEveryStep) {
    check_covering("CoreAgreesWithTheReferenceAtEveryStep",
                   "an undecided choice had no achievable way", [] {
                       GeneratedJob g = small_job(25);
                       Checks c;
                       c.reference = true;
                       return drive(g.job, gen_scenario(g.job), c).cover.none_achievable;
                   });
}

// Issue 16: the oracle decides on its own, from the job, the scenario and the
// history (oracle.hpp); the core agrees with it after every start and event, and
// every start is the one the oracle would make.
TEST(SchedulerReference, CoreAgreesWithTheIndependentOracleAtEveryStep) {
    check_covering(
        "CoreAgreesWithTheIndependentOracleAtEveryStep",
        "a choice re-opened, a correction, no achievable way, or a start that left its choice open",
        [] {
            GeneratedJob g = small_job(30);
            Checks c;
            c.oracle = true;
            c.failure_actions = 4; // failures re-open choices and insert recovery
            Outcome out = drive(g.job, gen_scenario(g.job), c);
            return out.cover.oracle_rules;
        });
}

// Issue 16: explain and blocked say what the oracle decided.
TEST(SchedulerQueries, ExplainAndBlockedAgreeWithTheOracle) {
    check_covering("ExplainAndBlockedAgreeWithTheOracle",
                   "explain named a decided choice or the level rule", [] {
                       GeneratedJob g = small_job(30);
                       Checks c;
                       c.explain = true;
                       return drive(g.job, gen_scenario(g.job), c).cover.explained_rule;
                   });
}

// Issue 16: determinism against the semantics. The tasks one schedule() starts
// are exactly those that the definition-order scan of docs/semantics.md section 8
// starts (the oracle's scan, not the core's ready list or scan order).
TEST(SchedulerTransitions, ScheduleStartsWhatTheDefinitionOrderScanStarts) {
    check_covering("ScheduleStartsWhatTheDefinitionOrderScanStarts",
                   "two ready tasks that one free actor could take", [] {
                       GeneratedJob g = small_job(30);
                       Checks c;
                       c.scan = true;
                       c.failure_actions = 6; // recovery copies change the scan order
                       Outcome out = drive(g.job, gen_scenario(g.job), c);
                       RC_CLASSIFY(out.cover.copies_scanned,
                                   "two or more starts with recovery copies in the order");
                       return out.cover.busy_scan;
                   });
}

RC_GTEST_PROP(SchedulerTransitions, BadEventsAreRejectedAndTheStateIsUnchanged, ()) {
    GeneratedJob g = small_job();
    Checks c;
    c.bad_events = true;
    drive(g.job, gen_scenario(g.job), c);
}

RC_GTEST_PROP(SchedulerTransitions, Determinism, ()) {
    GeneratedJob g = small_job();
    Scenario sc = gen_scenario(g.job);
    Outcome out = drive(g.job, sc, Checks{});
    State s = start(g.job, sc, StartOptions{6}).value();
    for (const Op& op : out.ops) {
        if (op.schedule) {
            s = schedule(s).state;
        } else {
            auto r = observe(s, op.event);
            RC_ASSERT(r.ok());
            s = std::move(r).value();
        }
    }
    RC_ASSERT(s == out.state);
}

RC_GTEST_PROP(SchedulerTransitions, OldStatesNeverChange, ()) {
    GeneratedJob g = small_job();
    Scenario sc = gen_scenario(g.job);
    Outcome out = drive(g.job, sc, Checks{});
    // replay, keeping the state after each op and what it said at the time
    State s = start(g.job, sc, StartOptions{6}).value();
    std::vector<std::pair<State, std::vector<Status>>> kept;
    auto statuses = [](const State& x) {
        std::vector<Status> v;
        for (NodeId n = 0; n < x.node_count(); ++n)
            v.push_back(x.status(n));
        return v;
    };
    for (const Op& op : out.ops) {
        s = op.schedule ? schedule(s).state : observe(s, op.event).value();
        kept.emplace_back(s, statuses(s));
    }
    for (const auto& [state, seen] : kept)
        RC_ASSERT(statuses(state) == seen);
}

} // namespace

namespace {

// What a driver reports as discarded (hrcplan run) it finds among the core's
// candidates: every task discarded after a transition and not before is one.
void check_candidates(const State& before, const State& after, const Effects& effects) {
    std::set<NodeId> c(effects.discard_candidates.begin(), effects.discard_candidates.end());
    for (NodeId x = 0; x < after.node_count(); ++x) {
        bool was = x < before.node_count() && discarded(before, x);
        if (discarded(after, x) && !was)
            RC_ASSERT(c.count(x) == 1u);
    }
}

RC_GTEST_PROP(SchedulerTransitions, EveryNewDiscardIsAmongTheTransitionsCandidates, ()) {
    GeneratedJob g = small_job();
    Checks c;
    c.failures = true;
    c.losses = true;
    Scenario sc = gen_scenario(g.job);
    Outcome o = drive(g.job, sc, c);
    // (a driver reports the discards of start() by looking at every task)
    State s = start(g.job, sc, StartOptions{6}).value();
    for (const Op& op : o.ops) {
        Effects effects;
        State next;
        if (op.schedule) {
            Scheduled sch = schedule(s);
            next = std::move(sch.state);
            effects = std::move(sch.effects);
        } else {
            Observed obs = observe_effects(s, op.event).value();
            next = std::move(obs.state);
            effects = std::move(obs.effects);
        }
        check_candidates(s, next, effects);
        s = std::move(next);
    }
}

} // namespace
