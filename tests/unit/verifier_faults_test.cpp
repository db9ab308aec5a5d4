// Issue 32: the verifier's own checks held to account on their own, not only
// through the agreement of two engines. A faulty core is planted through the
// explorer's CoreSteps seam (a scheduler that lies about its starts or skips one,
// an environment whose events go wrong), and each property the explorer checks
// (I1-I7) must fire on it: the right property, at the right depth, with a
// counterexample whose events the same faulty core takes. With the core's own
// transitions each job holds (I7's job aside, which is broken on purpose).
#include "test_util.hpp"

#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/verify_job.hpp>

#include <gtest/gtest.h>

#include <memory>

using namespace hrcplan;
using namespace hrcplan::testing;
using verify::CoreSteps;
using verify::Property;

namespace {

/// A step that may lie once (at most `times` lies in all, so that a verifier
/// whose check is broken ends instead of looping on the lie): `lie(s, core's
/// step)` returns the faulty step, or nothing to leave the core's.
CoreSteps lying_step(
    std::function<std::optional<Scheduled>(const State&, const std::optional<Scheduled>&)> lie,
    int times = 1) {
    auto left = std::make_shared<int>(times);
    CoreSteps c;
    c.step = [lie = std::move(lie), left](const State& s) -> std::optional<Scheduled> {
        auto core = schedule_step(s);
        if (*left > 0)
            if (auto faulty = lie(s, core)) {
                --*left;
                return faulty;
            }
        return core;
    };
    return c;
}

/// The events of a counterexample, taken by the same core: each must fit.
bool replays(const Job& job, const Scenario& sc, const std::vector<Event>& events,
             const CoreSteps& core) {
    auto st = start(job, sc);
    if (!st.ok())
        return false;
    auto settle = [&](State s) {
        for (int guard = 0; guard < 10000; ++guard) {
            auto step = core.step ? core.step(s) : schedule_step(s);
            if (!step)
                break;
            s = std::move(step->state);
        }
        return s;
    };
    State s = settle(st.value());
    for (const Event& e : events) {
        auto next = core.observe ? core.observe(s, e) : observe(s, e);
        if (!next.ok())
            return false;
        s = settle(std::move(next).value());
    }
    return true;
}

struct Expect {
    Property property;
    std::size_t depth;
    std::string says;
};

/// `make` gives a fresh faulty core for each search (a lying step counts its lies).
void expect_found(const Job& job, const std::function<CoreSteps()>& make, const Expect& want,
                  int k = 2) {
    const Scenario sc = full_scenario(job);
    for (bool reductions : {true, false}) {
        const CoreSteps core = make();
        verify::ExploreOptions o;
        o.max_failures = k;
        o.core = core;
        o.dead_tasks = reductions;
        o.symmetry = reductions;
        auto r = verify::explore(job, sc, o);
        ASSERT_TRUE(r.violation) << "the fault went unseen (reductions " << reductions << ")";
        EXPECT_EQ(r.violation->property, want.property)
            << verify::to_string(r.violation->property) << ": " << r.violation->message;
        EXPECT_EQ(r.violation->events.size(), want.depth) << r.violation->message;
        EXPECT_NE(r.violation->message.find(want.says), std::string::npos) << r.violation->message;
        EXPECT_TRUE(replays(job, sc, r.violation->events, make()));
    }
}

void expect_holds_with_the_core(const Job& job, int k = 2) {
    verify::ExploreOptions o;
    o.max_failures = k;
    auto r = verify::explore(job, full_scenario(job), o);
    EXPECT_FALSE(r.violation) << r.violation->message;
    EXPECT_TRUE(r.complete);
}

NodeId id_of(const Job& job, const char* name) {
    return *job.find(name);
}

// I1: the scheduler claims a start of a task that the choice discarded.
TEST(VerifierFaults, ANeededCheckSeesADiscardedTaskStart) {
    Job job = parse_ok("job \"i1\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R duration 2\ntask B \"b\" by H\n"
                       "task F \"final\" by H after A | B final\n");
    expect_holds_with_the_core(job);
    const NodeId b = id_of(job, "B");
    auto core = [b] {
        return lying_step(
            [b](const State& s, const std::optional<Scheduled>& step) -> std::optional<Scheduled> {
                if (step || s.status(b) != Status::pending || is_needed(s, b) ||
                    s.busy_with(0) != no_node)
                    return std::nullopt;
                return Scheduled{s, {Assignment{b, 0}}, {}};
            });
    };
    expect_found(job, core, {Property::needed, 0, "it was not needed"});
}

// I4: the scheduler claims a start on an actor that is busy.
TEST(VerifierFaults, ASafetyCheckSeesABusyActorTakeATask) {
    Job job = parse_ok("job \"i4\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R duration 2\ntask B \"b\" by any robot\n"
                       "task F \"final\" by H after A & B final\n");
    expect_holds_with_the_core(job);
    const NodeId b = id_of(job, "B");
    const ActorId r = *job.find_actor("R");
    auto core = [b, r] {
        return lying_step([b, r](const State& s,
                                 const std::optional<Scheduled>& step) -> std::optional<Scheduled> {
            // B waits for R; claim it on R while R runs A
            if (step || s.status(b) != Status::pending || s.busy_with(r) == no_node)
                return std::nullopt;
            return Scheduled{s, {Assignment{b, r}}, {}};
        });
    };
    expect_found(job, core, {Property::safety, 0, "the actor was running A"});
}

// I4, every condition of a start on its own: a claimed start when the core has
// none left at the root, of a task on an actor that breaks exactly one condition.
TEST(VerifierFaults, ASafetyCheckSeesEachBrokenConditionOfAStart) {
    Job job = parse_ok("job \"i4s\"\nactor H human\nactor R robot\nactor Q robot optional\n"
                       "task A \"a\" by R duration 2 uses press\ntask B \"b\" by H after A\n"
                       "task C \"c\" by any robot uses press\ntask D \"d\" by H\n"
                       "task E \"e\" by H\ntask F \"final\" by H after B & C & D & E final\n");
    Scenario without_q = full_scenario(job);
    without_q.present[*job.find_actor("Q")] = false;
    expect_holds_with_the_core(job);
    struct Lie {
        const char* task;
        const char* actor;
        bool q_absent;
        const char* says;
    };
    for (const Lie& lie :
         {Lie{"B", "H", false, "its precedence did not hold"},
          Lie{"C", "Q", false, "press was held by A"},
          Lie{"E", "Q", false, "the actor cannot take it"},
          Lie{"C", "Q", true, "the actor is absent"}, Lie{"A", "Q", false, "it was running"}}) {
        const NodeId t = id_of(job, lie.task);
        const ActorId a = *job.find_actor(lie.actor);
        auto make = [t, a] {
            return lying_step(
                [t, a](const State& s,
                       const std::optional<Scheduled>& step) -> std::optional<Scheduled> {
                    if (step)
                        return std::nullopt;
                    return Scheduled{s, {Assignment{t, a}}, {}};
                });
        };
        const Scenario sc = lie.q_absent ? without_q : full_scenario(job);
        verify::ExploreOptions o;
        o.core = make();
        auto r = verify::explore(job, sc, o);
        ASSERT_TRUE(r.violation) << lie.says;
        EXPECT_EQ(r.violation->property, Property::safety) << r.violation->message;
        EXPECT_EQ(r.violation->events.size(), 0u);
        EXPECT_NE(r.violation->message.find(lie.says), std::string::npos) << r.violation->message;
    }
}

// I5: the scheduler sends the level-2 operator down the novice way while
// something else runs (no waiver): the same fault as an off-by-one in `le <= L`.
TEST(VerifierFaults, ALevelRuleCheckSeesTheNoviceWayTakenByAnExpert) {
    Job job = parse_ok("job \"i5\"\nactor H human levels 1..2\nactor R robot\n"
                       "task P \"p\" by R duration 5\ntask N \"novice\" by H duration 3\n"
                       "task E \"expert\" by H level 2\n"
                       "task F \"final\" by H after (N | E) & P final\n");
    expect_holds_with_the_core(job);
    const NodeId n = id_of(job, "N"), e = id_of(job, "E");
    auto core = [n, e] {
        return lying_step([n, e](const State& s,
                                 const std::optional<Scheduled>& step) -> std::optional<Scheduled> {
            if (!step || step->assignments.size() != 1 || step->assignments[0].task != e)
                return std::nullopt;
            Scheduled faulty = *step;
            faulty.assignments[0].task = n;
            (void)s;
            return faulty;
        });
    };
    expect_found(job, core, {Property::level_rule, 0, "the equivalent E needs level 2"});
}

// I2: the environment's restorable failure of A is taken as a non-restorable one,
// so the restore path the job declares never comes and the final task is lost.
TEST(VerifierFaults, ARecoveryCheckSeesACoveredFailureLoseTheJob) {
    Job job =
        parse_ok("job \"i2\"\nactor H human\n"
                 "task A \"a\" by H retries 1 {\n  restore {\n    task back \"b\" by H\n  }\n}\n"
                 "task F \"final\" by H after A final\n");
    expect_holds_with_the_core(job);
    CoreSteps core;
    core.observe = [](const State& s, const Event& ev) -> Result<State> {
        if (const auto* f = std::get_if<Failed>(&ev); f && f->kind == FailureKind::restorable)
            return observe(s, Failed{f->task, FailureKind::non_restorable});
        return observe(s, ev);
    };
    expect_found(job, [core] { return core; },
                 {Property::recovery, 1, "the restore path of A is admissible"});
}

// I3: the scheduler never starts B, though B is ready and H is free.
TEST(VerifierFaults, AProgressCheckSeesAScheduleThatStopsStarting) {
    Job job = parse_ok("job \"i3\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R\ntask B \"b\" by H after A\n"
                       "task F \"final\" by H after B final\n");
    expect_holds_with_the_core(job);
    const NodeId b = id_of(job, "B");
    CoreSteps core;
    core.step = [b](const State& s) -> std::optional<Scheduled> {
        auto step = schedule_step(s);
        if (step && step->assignments.size() == 1 && step->assignments[0].task == b)
            return std::nullopt;
        return step;
    };
    expect_found(job, [core] { return core; },
                 {Property::progress, 1, "nothing runs and nothing can start"});
}

// I6: a completion that the core does not take: the run makes no progress.
TEST(VerifierFaults, ATerminationCheckSeesAMoveThatMakesNoProgress) {
    Job job = parse_ok("job \"i6\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R\ntask F \"final\" by H after A final\n");
    expect_holds_with_the_core(job);
    CoreSteps core;
    core.observe = [](const State& s, const Event& ev) -> Result<State> {
        if (const auto* d = std::get_if<Succeeded>(&ev); d && d->task == "A")
            return s; // the event is lost: A runs on
        return observe(s, ev);
    };
    expect_found(job, [core] { return core; }, {Property::termination, 1, "made no progress"});
}

// I7 with the core's own transitions: a job broken on purpose (the robot that A
// needs may leave), found at depth 1.
TEST(VerifierFaults, AResilienceCheckSeesARunThatEndsBlocked) {
    Job job = parse_ok("job \"i7\"\nactor H human\nactor R robot optional\n"
                       "task A \"a\" by R retries 1\ntask F \"final\" by H after A final\n");
    expect_found(job, [] { return CoreSteps{}; },
                 {Property::resilience, 1, "the run ends blocked"});
}

// The seam reaches the explorer through verify_job: a faulty core there turns a
// holding job into a violated verdict with the explorer's counterexample.
TEST(VerifierFaults, VerifyJobReportsTheFaultyCoresViolation) {
    Job job = parse_ok("job \"i3\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R\ntask B \"b\" by H after A\n"
                       "task F \"final\" by H after B final\n");
    const NodeId b = id_of(job, "B");
    verify::VerifyOptions o;
    o.spin = false;
    o.failure_sets = false;
    o.threads = 1;
    auto clean = verify::verify_job(job, o);
    EXPECT_TRUE(clean.holds) << clean.why;
    o.core.step = [b](const State& s) -> std::optional<Scheduled> {
        auto step = schedule_step(s);
        if (step && step->assignments.size() == 1 && step->assignments[0].task == b)
            return std::nullopt;
        return step;
    };
    auto faulty = verify::verify_job(job, o);
    EXPECT_FALSE(faulty.ok);
    EXPECT_FALSE(faulty.holds);
    ASSERT_FALSE(faulty.scenarios.empty());
    ASSERT_TRUE(faulty.scenarios[0].engines[0].counterexample);
    EXPECT_EQ(faulty.scenarios[0].engines[0].counterexample->property, Property::progress);
}

} // namespace
