// The invariants of SEMANTICS.md section 6 as RapidCheck properties over
// generated jobs, scenarios and event sequences (any interleaving of completions,
// failures, actor loss and return, level changes and bad events). Each invariant
// is its own named property; every start is checked on its exact pre-state
// (schedule_step) against the slow reference of reference.hpp.
#include "generators.hpp"
#include "reference.hpp"

#include <hrcplan/scheduler.hpp>

#include <gtest/gtest.h>
#include <algorithm>
#include <set>
#include <rapidcheck/gtest.h>

namespace {

using namespace hrcplan;
using namespace hrcplan::testing;

struct Checks {
    bool i1 = false, i2 = false, i3 = false, i4 = false, i5 = false, reference = false, bad_events = false;
    bool failures = true, losses = true;
};

/// One operation of a run: a schedule call or an event, for replay.
struct Op {
    bool schedule = false;
    Event event;
};

struct Outcome {
    State state;
    std::vector<Op> ops;
    bool ended = false; ///< finished, or nothing left that could happen
};

Scenario gen_scenario(const Job& job) {
    auto space = scenario_space(job, 4096);
    RC_PRE(!space.empty());
    return *rc::gen::elementOf(space);
}

void check_start(const State& pre, const Assignment& a, const Checks& c) {
    const auto& g = pre.graph();
    const Job& job = pre.job();
    NodeId x = a.task;
    TaskId o = g.nodes[x].origin;
    if (c.i1) // a task starts only while needed (a task of another alternative of a decided choice is
              // needed only when something else still uses it)
        RC_ASSERT(reference::needed(pre)[x]);
    if (c.i4) {
        RC_ASSERT(pre.status(x) == Status::pending); // failed tasks never start, done ones never run again
        RC_ASSERT(evaluate(g.formula(x), [&](TaskId u) { return pre.status(u) == Status::done; }));
        RC_ASSERT(pre.scenario().present[a.actor]);
        RC_ASSERT(can_take(job, o, a.actor, pre.scenario())); // the right actor, the level admissible
        RC_ASSERT(pre.busy_with(a.actor) == no_node);
        for (ResourceId r : job.resources(o))
            RC_ASSERT(pre.holder(r) == no_node);
    }
    if (c.i5 && job.actor(a.actor).kind == ActorKind::human && !reference::level_rule(pre, x, pre.scenario().level[a.actor])) {
        // the one exception: the rule is waived when nothing runs and nothing else could start
        for (ActorId b = 0; b < job.actor_count(); ++b)
            RC_ASSERT(pre.busy_with(b) == no_node);
        for (NodeId y : ready_tasks(pre))
            for (ActorId b = 0; b < job.actor_count(); ++b)
                if (can_take(job, g.nodes[y].origin, b, pre.scenario()) && job.actor(b).kind == ActorKind::human)
                    RC_ASSERT(!reference::level_rule(pre, y, pre.scenario().level[b]) || y == x ||
                              pre.graph().position[y] > pre.graph().position[x] ||
                              !evaluate(g.formula(y), [&](TaskId u) { return pre.status(u) == Status::done; }));
    }
}

void check_state(const State& s, const Checks& c) {
    const auto& g = s.graph();
    const Job& job = s.job();
    if (c.i4) {
        for (ActorId a = 0; a < job.actor_count(); ++a)
            if (NodeId x = s.busy_with(a); x != no_node) {
                RC_ASSERT(s.status(x) == Status::running);
                RC_ASSERT(s.run(x).actor == a);
            }
        for (NodeId x = 0; x < s.node_count(); ++x) {
            if (s.status(x) != Status::running)
                continue;
            RC_ASSERT(s.busy_with(s.run(x).actor) == x); // one task per actor
            for (ResourceId r : job.resources(g.nodes[x].origin))
                RC_ASSERT(s.holder(r) == x); // one running task per resource
        }
    }
    if (c.reference) {
        auto need = reference::needed(s);
        RC_ASSERT(needed_tasks(s) == need);
        RC_ASSERT(achievable_tasks(s) == reference::achievable(s));
        std::vector<NodeId> ready;
        for (NodeId x : scan_order(s)) {
            RC_ASSERT(discarded(s, x) == (s.status(x) == Status::pending && !need[x]));
            if (s.status(x) == Status::pending && need[x] &&
                evaluate(g.formula(x), [&](TaskId u) { return s.status(u) == Status::done; }))
                ready.push_back(x);
        }
        RC_ASSERT(ready_tasks(s) == ready);
        for (const auto& cp : g.choices) {
            if (cp.owner == no_node)
                continue;
            auto e = reference::exclusive(g, cp);
            RC_ASSERT(cp.exclusive.size() == e.sets.size());
            for (std::size_t i = 0; i < e.sets.size(); ++i) {
                RC_ASSERT(std::set<NodeId>(cp.exclusive[i].begin(), cp.exclusive[i].end()) == e.sets[i]);
                RC_ASSERT(std::set<NodeId>(cp.entries[i].begin(), cp.entries[i].end()) == e.entries[i]);
            }
        }
        for (NodeId x = 0; x < s.node_count(); ++x)
            RC_ASSERT(std::set<NodeId>(g.equivalents(x).begin(), g.equivalents(x).end()) ==
                      reference::equivalents(g, x));
    }
}

// A bad event of some kind for s; nullopt when s offers none of that kind.
std::optional<Event> bad_event(const State& s) {
    const Job& job = s.job();
    switch (*rc::gen::inRange(0, 5)) {
    case 0:
        return Event{Succeeded{"no_such_task"}};
    case 1:
        for (NodeId x = 0; x < s.node_count(); ++x)
            if (s.status(x) != Status::running)
                return Event{Failed{std::string(node_name(s, x)), FailureKind::restorable}};
        return std::nullopt;
    case 2:
        return Event{ActorLost{"nobody"}};
    case 3:
        for (ActorId a = 0; a < job.actor_count(); ++a)
            if (s.scenario().present[a])
                return Event{ActorJoined{job.actor(a).name}};
        return std::nullopt;
    default:
        for (ActorId a : job.humans())
            return Event{LevelChanged{job.actor(a).name, job.actor(a).max_level + 1}};
        return std::nullopt;
    }
}

bool recovery_applies(const State& s, NodeId x, FailureKind kind) {
    const Job& job = s.job();
    TaskId o = origin(s, x);
    if (s.failures() + 1 > s.options().max_failures)
        return false;
    auto admissible_block = [&](BlockId b) {
        if (b == no_block)
            return true;
        const Block& blk = job.block(b);
        for (TaskId t = blk.first; t < blk.first + blk.count; ++t)
            if (!admissible(job, t, s.scenario()))
                return false;
        return true;
    };
    if (kind == FailureKind::restorable && s.run(x).failures < job.retries(o))
        return admissible_block(job.restore_block(o));
    return job.correct_block(o) != no_block && admissible_block(job.correct_block(o));
}

Outcome drive(const Job& job, const Scenario& sc, const Checks& c, int max_steps = 300) {
    auto started = start(job, sc, StartOptions{6});
    RC_ASSERT(started.ok());
    Outcome out{started.value(), {}, false};
    State& s = out.state;
    for (int step = 0; step < max_steps; ++step) {
        State before = s;
        std::vector<Assignment> stepwise;
        while (auto next = schedule_step(s)) {
            check_start(s, next->assignments.front(), c);
            stepwise.push_back(next->assignments.front());
            s = next->state;
        }
        Scheduled whole = schedule(before);
        RC_ASSERT(whole.assignments == stepwise); // one pass equals repeated single starts
        RC_ASSERT(whole.state == s);
        out.ops.push_back({true, {}});
        check_state(s, c);
        if (finished(s)) {
            out.ended = true;
            return out;
        }
        std::vector<NodeId> running;
        for (NodeId x = 0; x < s.node_count(); ++x)
            if (s.status(x) == Status::running)
                running.push_back(x);
        if (c.i3 && reference::achievable(s)[s.graph().final])
            RC_ASSERT(!running.empty()); // progress: no deadlock while the final task is achievable
        std::vector<ActorId> absent, optional_present;
        for (ActorId a = 0; a < job.actor_count(); ++a) {
            if (!s.scenario().present[a])
                absent.push_back(a);
            else if (job.actor(a).optional)
                optional_present.push_back(a);
        }
        if (running.empty() && (absent.empty() || !c.losses)) {
            out.ended = true;
            return out;
        }
        int action = *rc::gen::inRange(0, 20); // 0-1 failures, 8-11 actors and levels, 11 bad events
        std::optional<Event> ev;
        if (c.bad_events && action == 11) {
            if (auto bad = bad_event(s)) {
                State copy = s;
                auto r = observe(s, *bad);
                RC_ASSERT(!r.ok());
                RC_ASSERT(!r.error().message.empty());
                RC_ASSERT(s == copy);
            }
            continue;
        }
        if (c.losses && action == 9 && !optional_present.empty())
            ev = ActorLost{job.actor(*rc::gen::elementOf(optional_present)).name};
        else if (c.losses && action == 10 && !absent.empty())
            ev = ActorJoined{job.actor(*rc::gen::elementOf(absent)).name};
        else if (c.losses && action == 8 && !job.humans().empty()) {
            ActorId h = *rc::gen::elementOf(job.humans());
            ev = LevelChanged{job.actor(h).name, *rc::gen::inRange(job.actor(h).min_level, job.actor(h).max_level + 1)};
        } else if (!running.empty()) {
            NodeId x = *rc::gen::elementOf(running);
            std::string name(node_name(s, x));
            if (c.failures && action < 2) {
                FailureKind kind = action == 0 ? FailureKind::restorable : FailureKind::non_restorable;
                bool applies = recovery_applies(s, x, kind);
                bool reachable = reference::achievable(s)[s.graph().final];
                auto r = observe(s, Failed{name, kind});
                RC_ASSERT(r.ok());
                out.ops.push_back({false, Failed{name, kind}});
                s = std::move(r).value();
                if (c.i2 && applies && reachable) // recovery keeps the final task reachable
                    RC_ASSERT(reference::achievable(s)[s.graph().final]);
                check_state(s, c);
                continue;
            }
            ev = Succeeded{name};
        }
        if (!ev)
            continue;
        auto r = observe(s, *ev);
        RC_ASSERT(r.ok());
        out.ops.push_back({false, *ev});
        s = std::move(r).value();
        check_state(s, c);
    }
    return out;
}

// Feasible by construction (the final task keeps a path the poorest scenario can
// take), with many recovery sections, so that runs get far and recover often.
// Up to 60 tasks; the reference comparison, quadratic per step, uses up to 25.
GeneratedJob small_job(int max_tasks = 60) {
    GenOptions o;
    o.max_tasks = max_tasks;
    o.feasible = true;
    o.recovery_every = 3;
    return *gen_job(o);
}

RC_GTEST_PROP(SchedulerInvariants, I1_NoTwoEquivalentPathsActive, ()) {
    GeneratedJob g = small_job();
    Checks c;
    c.i1 = true;
    drive(g.job, gen_scenario(g.job), c);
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
    for (std::uint32_t sub = (done_mask - 1) & done_mask; sub != done_mask; sub = (sub - 1) & done_mask) {
        RC_ASSERT(!is_plan(sub));
        if (sub == 0)
            break;
    }
}

RC_GTEST_PROP(SchedulerInvariants, I2_RecoveryKeepsTheFinalTaskReachable, ()) {
    GeneratedJob g = small_job();
    Checks c;
    c.i2 = true;
    drive(g.job, gen_scenario(g.job), c);
}

RC_GTEST_PROP(SchedulerInvariants, I3_ProgressNoDeadlock, ()) {
    GeneratedJob g = small_job();
    Checks c;
    c.i3 = true;
    drive(g.job, gen_scenario(g.job), c);
}

RC_GTEST_PROP(SchedulerInvariants, I4_Safety, ()) {
    GeneratedJob g = small_job();
    Checks c;
    c.i4 = true;
    Outcome out = drive(g.job, gen_scenario(g.job), c);
    // what the runs covered, printed by RapidCheck
    RC_CLASSIFY(finished(out.state), "finished");
    RC_CLASSIFY(!finished(out.state), "blocked or cut off");
    RC_CLASSIFY(out.state.node_count() > g.job.top_level_count(), "a recovery path was inserted");
    RC_CLASSIFY(out.ops.size() > 20, "more than 20 operations");
    RC_CLASSIFY(g.job.top_level_count() > 10, "more than 10 tasks");
}

RC_GTEST_PROP(SchedulerInvariants, I5_LevelRule, ()) {
    GeneratedJob g = small_job();
    Checks c;
    c.i5 = true;
    drive(g.job, gen_scenario(g.job), c);
}

RC_GTEST_PROP(SchedulerInvariants, I6_TerminationWithTheFailureBound, ()) {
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
        RC_CLASSIFY(why->find(" needs ") != std::string::npos, "blocked by an inadmissible task");
    }
}

RC_GTEST_PROP(SchedulerReference, CoreAgreesWithTheReferenceAtEveryStep, ()) {
    GeneratedJob g = small_job(25);
    Checks c;
    c.reference = true;
    drive(g.job, gen_scenario(g.job), c);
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
void check_candidates(const State& before, const State& after) {
    std::set<NodeId> c(after.discard_candidates().begin(), after.discard_candidates().end());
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
    State s = start(g.job, sc, StartOptions{6}).value();
    // at the start: every discarded task
    for (NodeId x = 0; x < s.node_count(); ++x)
        if (discarded(s, x))
            RC_ASSERT(std::count(s.discard_candidates().begin(), s.discard_candidates().end(), x) >= 1);
    for (const Op& op : o.ops) {
        State next = op.schedule ? schedule(s).state : observe(s, op.event).value();
        check_candidates(s, next);
        s = std::move(next);
    }
}

} // namespace
