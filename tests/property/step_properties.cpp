// hrcplan/run.hpp: one step of the core, and a run as a fold over it. The fold
// gives the states the hand fold (observe, then schedule) gives, and each step's
// effects say exactly what changed, checked against an O(n) recomputation.
#include "invariant_harness.hpp"

#include <hrcplan/run.hpp>
#include <hrcplan/scheduler.hpp>

#include <algorithm>
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

using namespace hrcplan;
using namespace hrcplan::testing;
using namespace hrcplan::testing::invariants;

namespace {

std::vector<NodeId> of_kind(const Step& s, EffectKind k) {
    std::vector<NodeId> out;
    for (const Effect& e : s.effects)
        if (e.kind == k)
            out.push_back(e.task);
    return out;
}

} // namespace

RC_GTEST_PROP(StepFold, ReplayIsTheHandFoldAndItsEffectsSayExactlyWhatChanged, ()) {
    GeneratedJob g = small_job();
    Scenario sc = gen_scenario(g.job);
    Outcome out = drive(g.job, sc, Checks{});
    const std::vector<Event> events = events_of(out);
    auto run = replay(g.job, sc, events, StartOptions{6});
    RC_ASSERT(run.ok());
    const Run& r = run.value();
    RC_ASSERT(!r.refused.has_value());
    RC_ASSERT(r.steps.size() == events.size() + 1);
    RC_ASSERT(!r.steps.front().event.has_value());
    // the hand fold, and the reference of each step's effects
    State before = r.initial;
    for (std::size_t k = 0; k < r.steps.size(); ++k) {
        const Step& st = r.steps[k];
        State observed = before;
        std::vector<Abandonment> abandoned;
        if (k > 0) {
            RC_ASSERT(st.event.has_value());
            auto o = observe_effects(before, events[k - 1]);
            RC_ASSERT(o.ok());
            observed = o.value().state;
            abandoned = o.value().effects.abandoned;
        }
        Scheduled sch = schedule(observed);
        RC_ASSERT(sch.state == st.state);
        RC_ASSERT(sch.assignments == st.assignments());
        abandoned.insert(abandoned.end(), sch.effects.abandoned.begin(),
                         sch.effects.abandoned.end());
        std::vector<NodeId> gone;
        for (const Abandonment& a : abandoned)
            gone.push_back(a.task);
        RC_ASSERT(of_kind(st, EffectKind::abandoned) == gone);
        // discarded: every task discarded after the move and not before, but for
        // the abandoned ones, in node order (before the opening move: none was)
        std::vector<NodeId> expected;
        for (NodeId x = 0; x < st.state.node_count(); ++x) {
            bool was = k > 0 && x < before.node_count() && discarded(before, x);
            if (discarded(st.state, x) && !was &&
                std::find(gone.begin(), gone.end(), x) == gone.end())
                expected.push_back(x);
        }
        RC_ASSERT(of_kind(st, EffectKind::discarded) == expected);
        std::vector<NodeId> copies;
        for (NodeId x = static_cast<NodeId>(k > 0 ? before.node_count() : 0);
             x < st.state.node_count(); ++x)
            if (x >= g.job.top_level_count())
                copies.push_back(x);
        RC_ASSERT(of_kind(st, EffectKind::recovered) == copies);
        // the job's end is said last, once
        const bool done = finished(st.state);
        const auto why = blocked(st.state);
        RC_ASSERT(of_kind(st, EffectKind::finished).size() == (done ? 1u : 0u));
        RC_ASSERT(of_kind(st, EffectKind::blocked).size() == (!done && why ? 1u : 0u));
        if (done || why) {
            RC_ASSERT(!st.effects.empty());
            RC_ASSERT(st.effects.back().kind ==
                      (done ? EffectKind::finished : EffectKind::blocked));
        }
        // the order a cell acts on: bound, abandoned by the event, recoveries,
        // discards, then the starts with what each abandoned
        auto rank = [](EffectKind kind) {
            switch (kind) {
            case EffectKind::bound_reached:
                return 0;
            case EffectKind::recovered:
                return 2;
            case EffectKind::discarded:
                return 3;
            case EffectKind::finished:
            case EffectKind::blocked:
                return 5;
            default:
                return 4;
            }
        };
        int last = 0;
        bool started = false;
        for (const Effect& e : st.effects) {
            if (e.kind == EffectKind::abandoned && !started) {
                RC_ASSERT(last <= 1);
                last = 1;
                continue;
            }
            started = started || e.kind == EffectKind::started;
            RC_ASSERT(rank(e.kind) >= last);
            last = rank(e.kind);
        }
        before = st.state;
    }
    RC_ASSERT(r.last() == out.state || !out.ops.back().schedule);
}

RC_GTEST_PROP(StepFold, AnEventThatDoesNotFitStopsTheRunAndChangesNothing, ()) {
    GeneratedJob g = small_job();
    Scenario sc = gen_scenario(g.job);
    State s = opening(start(g.job, sc, StartOptions{6}).value()).state;
    auto bad = bad_event(s);
    RC_PRE(bad.has_value());
    const State copy = s;
    auto r = step(s, *bad);
    RC_ASSERT(!r.ok());
    RC_ASSERT(s == copy);
    std::vector<Event> events{*bad};
    auto run = replay(g.job, sc, events, StartOptions{6});
    RC_ASSERT(run.ok());
    RC_ASSERT(run.value().steps.size() == 1u);
    RC_ASSERT(run.value().refused.has_value());
    RC_ASSERT(run.value().refused->index == 0u);
    RC_ASSERT(run.value().refused->error.message == r.error().message);
}
