// The harness of the scheduler's invariant properties (scheduler_properties.cpp):
// what a run checks at every step (Checks), what it met (Coverage), the
// generated runs themselves (drive) and the per-step checks against the
// reference (reference.hpp) and the oracle (oracle.hpp).
#pragma once

#include "coverage.hpp"
#include "generators.hpp"
#include "oracle.hpp"
#include "reference.hpp"

#include <hrcplan/scheduler.hpp>

#include <rapidcheck.h>

#include <algorithm>
#include <optional>
#include <set>
#include <vector>

namespace hrcplan::testing::invariants {

using namespace hrcplan;
using namespace hrcplan::testing;

struct Checks {
    bool i1 = false, i2 = false, i3 = false, i4 = false, i5 = false, reference = false,
         bad_events = false;
    bool failures = true, losses = true;
    /// Of the driver's 20 actions, how many are failures (restorable and
    /// non-restorable in turn); the rest are completions, losses, joins, levels.
    int failure_actions = 2;
    /// The independent oracle (oracle.hpp) follows the run and must agree with
    /// the core after every start and event, and choose every start itself.
    bool oracle = false;
    /// Every schedule() starts exactly what the oracle's definition-order scan starts.
    bool scan = false;
    /// explain and blocked say what the oracle knows (a decided choice, the level rule).
    bool explain = false;
};

/// What a run met: the states where each invariant bites (issue 16).
struct Coverage {
    bool real_choice_decided =
        false; ///< I1: a start decided a choice with two achievable alternatives
    bool recovered_reachable =
        false; ///< I2: a failure that recovery applies to, the final task reachable
    bool unreachable_or_reopened = false; ///< I3: the final task unreachable, or a choice re-opened
    bool resource_wait = false;           ///< I4: a ready task waited for a held resource
    bool level_bites = false; ///< I5: the level rule held a ready task back from a free human
    bool bound_or_blocked =
        false; ///< I6: the failure bound stopped a recovery, or the run ended blocked
    bool oracle_rules = false; ///< oracle: a re-opening, a correction, a choice with no achievable
                               ///< way, or a start that left its choice open
    bool busy_scan = false;    ///< scan: two ready tasks that one free actor could take
    bool copies_scanned =
        false; ///< scan: a schedule() started two or more tasks with recovery copies in the order
    bool none_achievable = false; ///< reference: an undecided choice with no achievable alternative
    bool explained_rule = false;  ///< explain: named a decided choice or the level rule for a task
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
    Coverage cover;
};

/// A scenario of the job's space; two times in three, when the space has one, a
/// scenario with several humans present at distinct levels (where the level rule
/// and its team clause bite).
inline Scenario gen_scenario(const Job& job) {
    auto space = scenario_space(job, 4096);
    RC_PRE(!space.empty());
    std::vector<Scenario> team;
    for (const Scenario& sc : space) {
        std::set<int> levels;
        int present = 0;
        for (ActorId h : job.humans())
            if (sc.present[h]) {
                ++present;
                levels.insert(sc.level[h]);
            }
        if (present >= 2 && static_cast<int>(levels.size()) == present)
            team.push_back(sc);
    }
    if (!team.empty() && *rc::gen::inRange(0, 3) != 0)
        return *rc::gen::elementOf(team);
    return *rc::gen::elementOf(space);
}

/// Did the level rule hold some ready task back from a free human who could take it?
inline bool level_rule_bites(const State& s) {
    const Job& job = s.job();
    for (NodeId y : ready_tasks(s))
        for (ActorId b : job.humans())
            if (s.busy_with(b) == no_node && can_take(job, origin(s, y), b, s.scenario()) &&
                !reference::level_rule(s, y, b))
                return true;
    return false;
}

/// Does x's start decide a choice between two or more achievable alternatives?
inline bool decides_a_real_choice(const State& pre, NodeId x) {
    const auto& g = hrcplan::detail::graph_of(pre);
    auto ach = achievable_tasks(pre);
    for (auto [c, i] : g.exclusive_in(x)) {
        if (pre.decision(c).alternative >= 0)
            continue;
        int achievable = 0;
        for (auto root : g.choices[c].alternatives)
            achievable +=
                evaluate(FormulaView(&g.formulas[root]), [&](TaskId u) { return bool(ach[u]); })
                    ? 1
                    : 0;
        if (achievable >= 2)
            return true;
    }
    return false;
}

inline void check_start(const State& pre, const Assignment& a, const Checks& c) {
    const auto& g = hrcplan::detail::graph_of(pre);
    const Job& job = pre.job();
    NodeId x = a.task;
    TaskId o = g.nodes[x].origin;
    if (c.i1) // a task starts only while needed (a task of another alternative of a decided choice
              // is needed only when something else still uses it)
        RC_ASSERT(reference::needed(pre)[x]);
    if (c.i4) {
        RC_ASSERT(pre.status(x) ==
                  Status::pending); // failed tasks never start, done ones never run again
        RC_ASSERT(evaluate(g.formula(x), [&](TaskId u) { return pre.status(u) == Status::done; }));
        RC_ASSERT(pre.scenario().present[a.actor]);
        RC_ASSERT(
            can_take(job, o, a.actor, pre.scenario())); // the right actor, the level admissible
        RC_ASSERT(pre.busy_with(a.actor) == no_node);
        for (ResourceId r : job.resources(o))
            RC_ASSERT(pre.holder(r) == no_node);
    }
    if (c.i5 && job.actor(a.actor).kind == ActorKind::human &&
        !reference::level_rule(pre, x, a.actor)) {
        // the one exception: the rule is waived when nothing runs and nothing else could start
        for (ActorId b = 0; b < job.actor_count(); ++b)
            RC_ASSERT(pre.busy_with(b) == no_node);
        for (NodeId y : ready_tasks(pre))
            for (ActorId b = 0; b < job.actor_count(); ++b)
                if (can_take(job, g.nodes[y].origin, b, pre.scenario()) &&
                    job.actor(b).kind == ActorKind::human)
                    RC_ASSERT(!reference::level_rule(pre, y, b) || y == x ||
                              hrcplan::detail::graph_of(pre).position[y] >
                                  hrcplan::detail::graph_of(pre).position[x] ||
                              !evaluate(g.formula(y),
                                        [&](TaskId u) { return pre.status(u) == Status::done; }));
    }
}

inline void check_state(const State& s, const Checks& c) {
    const auto& g = hrcplan::detail::graph_of(s);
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
                RC_ASSERT(std::set<NodeId>(cp.exclusive[i].begin(), cp.exclusive[i].end()) ==
                          e.sets[i]);
                RC_ASSERT(std::set<NodeId>(cp.entries[i].begin(), cp.entries[i].end()) ==
                          e.entries[i]);
            }
        }
        for (NodeId x = 0; x < s.node_count(); ++x)
            RC_ASSERT(std::set<NodeId>(g.equivalents(x).begin(), g.equivalents(x).end()) ==
                      reference::equivalents(g, x));
    }
}

// A bad event of some kind for s; nullopt when s offers none of that kind.
inline std::optional<Event> bad_event(const State& s) {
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

inline bool recovery_applies(const State& s, NodeId x, FailureKind kind) {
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
    // a retry needs x itself admissible again: a task whose operator's level dropped
    // while it ran stays achievable only until it ends (semantics section 8)
    if (kind == FailureKind::restorable && s.run(x).failures < job.retries(o))
        return admissible(job, o, s.scenario()) && admissible_block(job.restore_block(o));
    return job.correct_block(o) != no_block && admissible_block(job.correct_block(o));
}

// explain and blocked against the oracle: a discarded, achievable task exclusive to
// a way its choice was not decided for names that choice (the first such, by id);
// a ready human task that the level rule keeps from the first free human who could
// take it says so; blocked() is silent while something runs or can start and the
// goals are achievable, and names a cause when they are not.
inline void check_explain(const State& s, const oracle::Oracle& o, Coverage& cov) {
    const auto& g = hrcplan::detail::graph_of(s);
    const Job& job = s.job();
    auto need = o.needed();
    auto ach = o.achievable();
    bool runs = false;
    for (ActorId a = 0; a < job.actor_count(); ++a)
        runs = runs || s.busy_with(a) != no_node;
    auto why = blocked(s);
    if (final_achievable(s) && (runs || schedule_step(s)))
        RC_ASSERT(!why.has_value());
    if (!final_achievable(s)) {
        RC_ASSERT(why.has_value());
        RC_ASSERT(why->find(" cannot be reached: ") != std::string::npos);
    }
    for (NodeId x = 0; x < s.node_count(); ++x) {
        if (o.status(x) != Status::pending)
            continue;
        std::string name(node_name(s, x));
        if (!need[x] && ach[x]) {
            for (std::uint32_t ch = 0; ch < g.choices.size(); ++ch) {
                const auto& cp = g.choices[ch];
                int d = o.decision(ch);
                if (cp.owner == no_node || d < 0)
                    continue;
                auto e = reference::exclusive(g, cp);
                bool against = false;
                for (std::size_t i = 0; i < e.sets.size(); ++i)
                    against = against || (e.sets[i].count(x) && static_cast<int>(i) != d);
                if (!against)
                    continue;
                std::string text = explain(s, x);
                if (FormulaView(&g.formulas[cp.alternatives[static_cast<std::size_t>(d)]]).kind() ==
                    FormulaView::Kind::truth) {
                    // decided for `true`: said in words (issue 24)
                    RC_ASSERT(text.rfind(name + " is discarded: it is not needed: " +
                                             std::string(node_name(s, cp.owner)) + "'s precedence ",
                                         0) == 0);
                    RC_ASSERT(text.find(" holds without it") != std::string::npos);
                    cov.explained_rule = true;
                    break;
                }
                RC_ASSERT(text.rfind(name + " is discarded: the choice ", 0) == 0);
                RC_ASSERT(text.find(" of " + std::string(node_name(s, cp.owner)) +
                                    " was decided for ") != std::string::npos);
                cov.explained_rule = true;
                break;
            }
        }
        if (need[x] && o.human_task(x) && o.holds_on_done(g.formula(x)) && o.resources_free(x) &&
            !startable(s, x)) {
            for (ActorId a = 0; a < job.actor_count(); ++a) {
                if (!can_take(job, origin(s, x), a, s.scenario()))
                    continue;
                if (s.busy_with(a) != no_node)
                    continue;
                if (!o.level_rule(x, a, need, ach)) {
                    std::string text = explain(s, x);
                    if (text.find(" suits operator " + job.actor(a).name + " at level " +
                                  std::to_string(s.scenario().level[a]) + " better") ==
                        std::string::npos)
                        RC_FAIL("explain says: " + text);
                    cov.explained_rule = true;
                }
                break;
            }
        }
    }
}

inline Outcome drive(const Job& job, const Scenario& sc, const Checks& c, int max_steps = 300) {
    auto started = start(job, sc, StartOptions{6});
    RC_ASSERT(started.ok());
    Outcome out{started.value(), {}, false, {}};
    State& s = out.state;
    Coverage& cov = out.cover;
    std::optional<oracle::Oracle> orc;
    if (c.oracle || c.scan || c.explain) {
        orc.emplace(job, sc, 6, s);
        if (c.oracle)
            orc->agree(s);
    }
    auto cover_state = [&](const State& x, bool bound_stopped = false) {
        if (!final_achievable(x))
            cov.unreachable_or_reopened = true;
        for (std::size_t ch = 0; ch < choice_count(x); ++ch)
            if (x.decision(ch).by == DecidedBy::reopened)
                cov.unreachable_or_reopened = true;
        if (bound_stopped)
            cov.bound_or_blocked = true;
    };
    for (int step = 0; step < max_steps; ++step) {
        State before = s;
        std::vector<Assignment> stepwise;
        std::vector<Assignment> scanned; // what the semantics' definition-order scan starts
        if (c.scan) {
            oracle::Oracle copy = *orc;
            while (auto a = copy.next_start()) {
                scanned.push_back(*a);
                copy.start(a->task, a->actor);
            }
        }
        while (auto next = schedule_step(s)) {
            const Assignment& a = next->assignments.front();
            check_start(s, a, c);
            if (c.i1 && !cov.real_choice_decided)
                cov.real_choice_decided = decides_a_real_choice(s, a.task);
            if (c.i5 && !cov.level_bites && job.actor(a.actor).kind == ActorKind::human)
                cov.level_bites = level_rule_bites(s);
            if (c.oracle) {
                auto expected = orc->next_start();
                RC_ASSERT(expected.has_value());
                RC_ASSERT(expected->task == a.task);
                RC_ASSERT(expected->actor == a.actor);
            }
            if (orc && !c.scan) // with c.scan, the oracle follows the whole schedule below
                orc->start(a.task, a.actor);
            if (c.oracle)
                orc->agree(next->state);
            stepwise.push_back(a);
            s = next->state;
        }
        if (c.oracle)
            RC_ASSERT(!orc->next_start().has_value());
        Scheduled whole = schedule(before);
        RC_ASSERT(whole.assignments == stepwise); // one pass equals repeated single starts
        RC_ASSERT(whole.state == s);
        if (c.scan) {
            RC_ASSERT(whole.assignments ==
                      scanned); // and the definition-order scan of the semantics
            for (const Assignment& a : whole.assignments)
                orc->start(a.task, a.actor);
            // the scan order decided: two ready tasks that one free actor could take
            const auto& rd = ready_tasks(before);
            for (ActorId a = 0; a < job.actor_count() && !cov.busy_scan; ++a) {
                if (before.busy_with(a) != no_node)
                    continue;
                int able = 0;
                for (NodeId y : rd)
                    able += can_take(job, origin(before, y), a, before.scenario()) ? 1 : 0;
                cov.busy_scan = able >= 2;
            }
            if (s.node_count() > job.top_level_count() && whole.assignments.size() >= 2)
                cov.copies_scanned = true;
        }
        out.ops.push_back({true, {}});
        check_state(s, c);
        cover_state(s);
        if (c.explain)
            check_explain(s, *orc, cov);
        if (c.i4 && !cov.resource_wait)
            for (NodeId y : ready_tasks(s))
                for (ResourceId r : job.resources(origin(s, y)))
                    if (s.holder(r) != no_node)
                        cov.resource_wait = true;
        if (c.reference && !cov.none_achievable) {
            auto ach = achievable_tasks(s);
            for (std::size_t ch = 0; ch < choice_count(s); ++ch) {
                const auto& cp = hrcplan::detail::graph_of(s).choices[ch];
                if (cp.owner == no_node || s.status(cp.owner) != Status::pending ||
                    s.decision(ch).alternative >= 0)
                    continue;
                bool some = false;
                for (auto root : cp.alternatives)
                    some =
                        some || evaluate(FormulaView(&hrcplan::detail::graph_of(s).formulas[root]),
                                         [&](TaskId u) { return bool(ach[u]); });
                if (!some)
                    cov.none_achievable = true;
            }
        }
        if (orc)
            cov.oracle_rules =
                orc->reopened || orc->corrected || orc->none_achievable || orc->start_kept_open;
        if (finished(s)) {
            out.ended = true;
            return out;
        }
        std::vector<NodeId> running;
        for (NodeId x = 0; x < s.node_count(); ++x)
            if (s.status(x) == Status::running)
                running.push_back(x);
        if (c.i3 && reference::achievable(s)[hrcplan::detail::graph_of(s).final])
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
            if (!finished(s))
                cov.bound_or_blocked = true;
            return out;
        }
        // 0 .. failure_actions-1 failures, 8-11 actors and levels, 11 bad events,
        // 12-16 a loss during recovery when one is possible
        int action = *rc::gen::inRange(0, 20);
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
        // losses during recovery: an optional actor running a recovery copy is lost
        // one time in four
        std::vector<ActorId> recovering;
        for (ActorId a : optional_present)
            if (NodeId x = s.busy_with(a);
                x != no_node && hrcplan::detail::graph_of(s).nodes[x].serves != no_node)
                recovering.push_back(a);
        if (c.losses && !recovering.empty() && action >= 12 && action < 17)
            ev = ActorLost{job.actor(*rc::gen::elementOf(recovering)).name};
        else if (c.losses && action == 9 && !optional_present.empty())
            ev = ActorLost{job.actor(*rc::gen::elementOf(optional_present)).name};
        else if (c.losses && action == 10 && !absent.empty())
            ev = ActorJoined{job.actor(*rc::gen::elementOf(absent)).name};
        else if (c.losses && action == 8 && !job.humans().empty()) {
            ActorId h = *rc::gen::elementOf(job.humans());
            ev = LevelChanged{job.actor(h).name, *rc::gen::inRange(job.actor(h).min_level,
                                                                   job.actor(h).max_level + 1)};
        } else if (!running.empty()) {
            NodeId x = *rc::gen::elementOf(running);
            if (c.failures && action < c.failure_actions && c.failure_actions > 2) {
                // failures aimed at the tasks that declare recovery
                std::vector<NodeId> recoverable;
                for (NodeId y : running)
                    if (job.restore_block(origin(s, y)) != no_block ||
                        job.correct_block(origin(s, y)) != no_block)
                        recoverable.push_back(y);
                if (!recoverable.empty())
                    x = *rc::gen::elementOf(recoverable);
            }
            std::string name(node_name(s, x));
            if (c.failures && action < c.failure_actions) {
                FailureKind kind =
                    action % 2 == 0 ? FailureKind::restorable : FailureKind::non_restorable;
                bool applies = recovery_applies(s, x, kind);
                bool reachable = reference::achievable(s)[hrcplan::detail::graph_of(s).final];
                auto r = observe_effects(s, Failed{name, kind});
                RC_ASSERT(r.ok());
                out.ops.push_back({false, Failed{name, kind}});
                const bool bound_stopped = r.value().effects.bound_stopped_recovery;
                s = std::move(r).value().state;
                if (c.i2 && applies && reachable) { // recovery keeps the final task reachable
                    RC_ASSERT(reference::achievable(s)[hrcplan::detail::graph_of(s).final]);
                    cov.recovered_reachable = true;
                }
                check_state(s, c);
                cover_state(s, bound_stopped);
                if (orc) {
                    orc->observe(Failed{name, kind}, s);
                    if (c.oracle)
                        orc->agree(s);
                    if (c.explain)
                        check_explain(s, *orc, cov);
                }
                continue;
            }
            ev = Succeeded{name};
        }
        if (!ev)
            continue;
        auto r = observe_effects(s, *ev);
        RC_ASSERT(r.ok());
        out.ops.push_back({false, *ev});
        const bool bound_stopped = r.value().effects.bound_stopped_recovery;
        s = std::move(r).value().state;
        check_state(s, c);
        cover_state(s, bound_stopped);
        if (orc) {
            orc->observe(*ev, s);
            if (c.oracle)
                orc->agree(s);
            if (c.explain)
                check_explain(s, *orc, cov);
        }
    }
    return out;
}

/// The events of a driven run, in order, without its schedule steps: what
/// replay() takes to fold the same run.
inline std::vector<Event> events_of(const Outcome& out) {
    std::vector<Event> events;
    for (const Op& op : out.ops)
        if (!op.schedule)
            events.push_back(op.event);
    return events;
}

// Feasible by construction (the final task keeps a path the poorest scenario can
// take), with many recovery sections, so that runs get far and recover often.
// Up to 60 tasks; the reference comparison, quadratic per step, uses up to 25.
// Issue 16: mixed with jobs that reach the rules (generators.hpp, gen_rules_job).
inline GeneratedJob small_job(int max_tasks = 60) {
    return *gen_mixed_job(max_tasks);
}

} // namespace hrcplan::testing::invariants
