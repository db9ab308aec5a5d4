#include "test_util.hpp"

#include <hrcplan/scheduler.hpp>
#include <hrcplan/simulate.hpp>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

Job casing() {
    return parse_ok(slurp(source_path("models/casing-assembly.job")));
}

Scenario level(const Job& job, int l, bool robot = true) {
    Scenario s = full_scenario(job);
    s.level[*job.find_actor("H")] = l;
    s.present[*job.find_actor("R")] = robot;
    return s;
}

State must(Result<State> r) {
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return std::move(r).value();
}

NodeId node(const State& s, const char* name) {
    return *find_node(s, name);
}

std::vector<std::string> started(const Simulation& sim) {
    std::vector<std::string> out;
    for (const auto& e : sim.events)
        if (e.kind == "start")
            out.push_back(e.task);
    return out;
}

TEST(Scheduler, NoviceWiresStepByStep) {
    Job job = casing();
    auto sim = simulate(job, level(job, 1), {});
    ASSERT_TRUE(sim.ok());
    EXPECT_TRUE(sim.value().summary.finished);
    EXPECT_EQ(started(sim.value()), (std::vector<std::string>{"T1", "T2", "T3", "T4", "T5", "T6",
                                                              "T10", "T11", "T12", "T13", "T15"}));
}

TEST(Scheduler, ExpertWiresAtOnce) {
    Job job = casing();
    auto sim = simulate(job, level(job, 2), {});
    EXPECT_EQ(started(sim.value()),
              (std::vector<std::string>{"T1", "T2", "T3", "T4", "T5", "T6", "T14", "T15"}));
}

TEST(Scheduler, WithoutTheRobotTheOperatorPlacesTheConnectors) {
    Job job = casing();
    auto sim = simulate(job, level(job, 1, false), {});
    EXPECT_EQ(started(sim.value()), (std::vector<std::string>{"T1", "T2", "T7", "T8", "T9", "T10",
                                                              "T11", "T12", "T13", "T15"}));
}

TEST(Scheduler, RestoreRetryThenCorrect) {
    Job job = casing();
    SimulationScript script;
    script.failures["T4"] = {FailureKind::restorable, FailureKind::restorable};
    auto sim = simulate(job, level(job, 2), script);
    ASSERT_TRUE(sim.value().summary.finished);
    EXPECT_EQ(
        started(sim.value()),
        (std::vector<std::string>{"T1", "T2", "T3", "T4", "T4.restore1.ask", "T4.restore1.home",
                                  "T4", "T4.correct1.ask", "T4.correct1.home", "T4.correct1.fix",
                                  "T5", "T6", "T14", "T15"}));
    const State& end = sim.value().final_state;
    EXPECT_EQ(end.status(node(end, "T4")), Status::failed);
    EXPECT_EQ(explain(end, node(end, "T4")),
              "T4 failed; the correct path ending in T4.correct1.fix goes around it");
}

TEST(Scheduler, FluencyMetricsAsDefined) {
    Job job = casing();
    auto sim = simulate(job, level(job, 2), {});
    const SimulationSummary& m = sim.value().summary;
    ASSERT_DOUBLE_EQ(m.makespan, 21);
    // H: T1 0-1, T2 1-4, T14 15-20, T15 20-21: busy 10, idle 11 of 21
    EXPECT_DOUBLE_EQ(m.actors[0].busy, 10);
    EXPECT_DOUBLE_EQ(m.fluency.human_idle, 11.0 / 21.0);
    // R: T3-T6 4-15: busy 11, idle 10 of 21
    EXPECT_DOUBLE_EQ(m.fluency.robot_idle, 10.0 / 21.0);
    // never both busy: the job is sequential at level 2
    EXPECT_DOUBLE_EQ(m.fluency.concurrent_activity, 0);
    // R waits for T2, which H runs (1-4); H waits for T6, which R runs (12-15):
    // 3 + 3 of 21 + 21 present
    EXPECT_DOUBLE_EQ(m.actors[1].functional_delay, 3);
    EXPECT_DOUBLE_EQ(m.actors[0].functional_delay, 3);
    EXPECT_DOUBLE_EQ(m.fluency.functional_delay, 6.0 / 42.0);
    EXPECT_DOUBLE_EQ(m.wasted, 0);
}

TEST(Scheduler, ParallelProductsShareTheStationsNeverAtOnce) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly-parallel.job")));
    auto sim = simulate(job, full_scenario(job), {});
    ASSERT_TRUE(sim.value().summary.finished);
    EXPECT_NEAR(sim.value().summary.fluency.concurrent_activity, 10.0 / 28.0,
                1e-9); // 1-3, 4-7, 13-18 of 28
    // replay the trace: at no time do two running tasks use the same station
    std::map<std::string, std::string> holder;
    for (const auto& e : sim.value().events) {
        if (e.kind != "start" && e.kind != "succeeded")
            continue;
        TaskId t = *job.find(e.task);
        for (ResourceId r : job.resources(t)) {
            std::string res(job.resource_name(r));
            if (e.kind == "start") {
                EXPECT_EQ(holder.count(res), 0u)
                    << e.task << " and " << holder[res] << " in " << res;
                holder[res] = e.task;
            } else {
                holder.erase(res);
            }
        }
    }
}

TEST(Scheduler, RobotLostMidPhaseOneTheOperatorTakesOver) {
    Job job = casing();
    SimulationScript script;
    script.losses.emplace_back("R", 7.0);
    auto sim = simulate(job, level(job, 1), script);
    ASSERT_TRUE(sim.value().summary.finished) << sim.value().summary.blocked;
    auto s = started(sim.value());
    EXPECT_EQ(std::vector<std::string>(s.begin() + 4, s.end()),
              (std::vector<std::string>{"T7", "T8", "T9", "T10", "T11", "T12", "T13", "T15"}));
}

TEST(Scheduler, ExplainsDiscardsAndTheLevelRule) {
    Job job = casing();
    State s = must(start(job, level(job, 2)));
    s = schedule(s).state;                                 // T1
    s = schedule(must(observe(s, Succeeded{"T1"}))).state; // T2
    s = schedule(must(observe(s, Succeeded{"T2"}))).state; // T3 starts, choice decided
    EXPECT_EQ(explain(s, node(s, "T7")),
              "T7 is discarded: the choice T6 | T9 of T10 was decided for T6 when T3 started");
    EXPECT_TRUE(discarded(s, node(s, "T7")));
    EXPECT_EQ(explain(s, node(s, "T3")), "T3 is running on R");
    EXPECT_EQ(explain(s, node(s, "T4")), "T4 waits for T3 (T3 running)");
    for (const char* t : {"T3", "T4", "T5", "T6"})
        s = schedule(must(observe(s, Succeeded{t}))).state;
    EXPECT_EQ(s.status(node(s, "T14")), Status::running);
    State before = must(start(job, level(job, 2)));
    // T10 waits at the moment both are ready: rebuild that state without scheduling T14
    for (const char* t : {"T1", "T2", "T3", "T4", "T5", "T6"}) {
        before = schedule(before).state;
        before = must(observe(before, Succeeded{t}));
    }
    EXPECT_EQ(explain(before, node(before, "T10")),
              "T10 waits: T14 (level 2) suits operator H at level 2 better");
    EXPECT_EQ(explain(before, node(before, "T14")), "T14 is startable on H");
}

TEST(Scheduler, BadEventsAreErrorsAndLeaveTheStateAsItWas) {
    Job job = casing();
    State s = schedule(must(start(job, level(job, 1)))).state;
    struct Case {
        Event e;
        std::string message;
    } cases[] = {
        {Succeeded{"T99"}, "unknown task 'T99'"},
        {Succeeded{"T2"}, "T2 is not running: it is pending"},
        {Failed{"T3", FailureKind::restorable}, "T3 is not running: it is pending"},
        {ActorLost{"Q"}, "unknown actor 'Q'"},
        {ActorJoined{"R"}, "R is already present"},
        {LevelChanged{"H", 3}, "level 3 is outside H's levels 1..2"},
        {LevelChanged{"R", 1}, "R is a robot: only humans have levels"},
    };
    for (const auto& c : cases) {
        State copy = s;
        auto r = observe(s, c.e);
        ASSERT_FALSE(r.ok()) << describe(c.e);
        EXPECT_EQ(r.error().message, c.message);
        EXPECT_EQ(s, copy);
    }
    State done = must(observe(s, Succeeded{"T1"}));
    auto again = observe(done, Succeeded{"T1"});
    ASSERT_FALSE(again.ok());
    EXPECT_EQ(again.error().message, "T1 is not running: it is done");
}

TEST(Scheduler, StartRejectsScenariosOutsideTheJob) {
    Job job = casing();
    Scenario s = full_scenario(job);
    s.present[*job.find_actor("H")] = false;
    auto r = start(job, s);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().message, "H is not optional: every scenario has it");
    s = full_scenario(job);
    s.level[0] = 7;
    EXPECT_FALSE(start(job, s).ok());
}

// What a state says, as plain values: for checking that old states never change.
std::vector<std::string> observable(const State& s) {
    std::vector<std::string> out;
    for (NodeId x = 0; x < s.node_count(); ++x)
        out.push_back(std::string(node_name(s, x)) + ":" + std::string(to_string(s.status(x))) +
                      ":" + std::to_string(s.run(x).actor));
    for (std::size_t c = 0; c < choice_count(s); ++c)
        out.push_back(describe_choice(s, c));
    return out;
}

TEST(Scheduler, AStateKeptFromStepThreeIsUnchangedAfterStepThreeHundred) {
    Job job = parse_ok(slurp(source_path("models/gearbox-assembly.job")));
    State s = must(start(job, full_scenario(job)));
    std::optional<State> kept;
    std::vector<std::string> kept_view;
    int step = 0;
    // run the job many times over by restarting from the end state's job
    while (step < 300) {
        auto sched = schedule(s);
        s = sched.state;
        ++step;
        if (step == 3) {
            kept = s;
            kept_view = observable(s);
        }
        NodeId running = no_node;
        for (NodeId x = 0; x < s.node_count(); ++x)
            if (s.status(x) == Status::running) {
                running = x;
                break;
            }
        if (running == no_node) {
            s = must(start(job, full_scenario(job))); // finished: go again
            continue;
        }
        // every third completion fails restorably, so recovery rewrites the graph too
        Event e = step % 3 == 0
                      ? Event{Failed{std::string(node_name(s, running)), FailureKind::restorable}}
                      : Event{Succeeded{std::string(node_name(s, running))}};
        s = must(observe(s, e));
        ++step;
    }
    ASSERT_TRUE(kept);
    EXPECT_EQ(observable(*kept), kept_view);
}

TEST(Scheduler, SameEventsSameDecisions) {
    Job job = parse_ok(slurp(source_path("models/gearbox-assembly.job")));
    SimulationScript script;
    script.failures["B1"] = {FailureKind::non_restorable};
    script.losses.emplace_back("R2", 5);
    auto a = simulate(job, full_scenario(job), script);
    auto b = simulate(job, full_scenario(job), script);
    ASSERT_EQ(a.value().events.size(), b.value().events.size());
    for (std::size_t i = 0; i < a.value().events.size(); ++i) {
        EXPECT_EQ(a.value().events[i].kind, b.value().events[i].kind);
        EXPECT_EQ(a.value().events[i].task, b.value().events[i].task);
        EXPECT_EQ(a.value().events[i].time, b.value().events[i].time);
    }
    EXPECT_EQ(a.value().final_state, b.value().final_state);
}

TEST(Scheduler, NoRecoveryLeftBlocksWithAReason) {
    Job job = parse_ok("job \"x\"\nactor H human\nactor R robot\ntask A \"a\" by R\ntask F \"f\" "
                       "by H after A final\n");
    SimulationScript script;
    script.failures["A"] = {FailureKind::non_restorable};
    auto sim = simulate(job, full_scenario(job), script);
    ASSERT_FALSE(sim.value().summary.finished);
    EXPECT_EQ(sim.value().summary.blocked, "final task F cannot be reached: A failed");
}

TEST(Scheduler, PlainRetryWithoutRestorePath) {
    Job job = parse_ok(
        "job \"x\"\nactor H human\ntask A \"a\" by H retries 2\ntask F \"f\" by H after A final\n");
    SimulationScript script;
    script.failures["A"] = {FailureKind::restorable, FailureKind::restorable};
    auto sim = simulate(job, full_scenario(job), script);
    EXPECT_TRUE(sim.value().summary.finished);
    EXPECT_EQ(started(sim.value()), (std::vector<std::string>{"A", "A", "A", "F"}));
    script.failures["A"] = {FailureKind::restorable, FailureKind::restorable,
                            FailureKind::restorable};
    EXPECT_FALSE(simulate(job, full_scenario(job), script).value().summary.finished);
}

TEST(Scheduler, TheFailureBoundEndsEveryRun) {
    Job job = parse_ok("job \"x\"\nactor H human\ntask A \"a\" by H retries 100\ntask F \"f\" by H "
                       "after A final\n");
    SimulationScript script;
    script.failures["A"] = std::vector<FailureKind>(200, FailureKind::restorable);
    auto sim = simulate(job, full_scenario(job), script, StartOptions{5});
    EXPECT_FALSE(sim.value().summary.finished);
    EXPECT_EQ(started(sim.value()).size(), 6u); // 5 failures retried, the 6th is past the bound
}

TEST(Scheduler, AnyHumanGoesToTheFirstFreeAdmissibleHuman) {
    Job job = parse_ok("job \"x\"\nactor A human levels 1..2\nactor B human levels 1..3\n"
                       "task T1 \"t\" by any human level 3\ntask T2 \"t\" by any human\n"
                       "task F \"f\" by any human after T1 & T2 final\n");
    State s = must(start(job, full_scenario(job)));
    auto sched = schedule(s);
    ASSERT_EQ(sched.assignments.size(), 2u);
    EXPECT_EQ(sched.assignments[0].actor, *job.find_actor("B")); // only B reaches level 3
    EXPECT_EQ(sched.assignments[1].actor, *job.find_actor("A"));
}

TEST(Scheduler, LevelChangeMidJobSwitchesThePath) {
    Job job = casing();
    State s = must(start(job, level(job, 1)));
    for (const char* t : {"T1", "T2", "T3", "T4", "T5", "T6"}) {
        s = schedule(s).state;
        s = must(observe(s, Succeeded{t}));
    }
    s = must(observe(s, LevelChanged{"H", 2}));
    auto sched = schedule(s);
    ASSERT_EQ(sched.assignments.size(), 1u);
    EXPECT_EQ(node_name(sched.state, sched.assignments[0].task), "T14");
}

TEST(Scheduler, ActorReturnsAndWorksAgain) {
    Job job = parse_ok("job \"x\"\nactor H human\nactor R robot optional\ntask A \"a\" by R\n"
                       "task F \"f\" by H after A final\n");
    State s = must(start(job, full_scenario(job)));
    s = must(observe(s, ActorLost{"R"}));
    EXPECT_TRUE(schedule(s).assignments.empty());
    EXPECT_EQ(*blocked(s), "final task F cannot be reached: A needs R (absent)");
    s = must(observe(s, ActorJoined{"R"}));
    EXPECT_FALSE(blocked(s));
    EXPECT_EQ(schedule(s).assignments.size(), 1u);
}

// Normalization leaves the choices whose owner is running as they are (docs/
// semantics.md 4; issue 16, mutant choice-normalize-any-owner): V's start decides
// `U | V` of K for V; U, needed by Y anyway, is done first, so K starts by U while V
// runs; the robot's loss then makes V's way unachievable, and the running K's
// choice stays decided for V.
TEST(Scheduler, NormalizationLeavesARunningOwnersChoiceAsItIs) {
    Job job = parse_ok(R"(job "running-owner"
actor H human
actor R robot
actor R1 robot optional
task V "Robot way" by R1
task U "Hand way" by H
task K "Join" by R after U | V
task Y "Uses the hand way" by H after U
task F "Finish" by H after K & Y final
)");
    State s = start(job, full_scenario(job)).value();
    s = schedule(s).state;
    ASSERT_EQ(s.status(*job.find("V")), Status::running);
    ASSERT_EQ(s.status(*job.find("U")), Status::running);
    auto k_choice = [&] {
        for (std::size_t c = 0; c < choice_count(s); ++c)
            if (describe_choice(s, c).find(" of K ") != std::string::npos)
                return describe_choice(s, c);
        return std::string();
    };
    EXPECT_EQ(k_choice(), "the choice U | V of K is decided for V when V started");
    s = observe(s, Succeeded{"U"}).value();
    s = schedule(s).state;
    ASSERT_EQ(s.status(*job.find("K")), Status::running);
    s = observe(s, ActorLost{"R1"}).value();
    EXPECT_EQ(s.status(*job.find("V")), Status::pending);
    EXPECT_EQ(k_choice(), "the choice U | V of K is decided for V when V started");
    s = observe(s, Succeeded{"K"}).value();
    s = schedule(s).state;
    s = observe(s, Succeeded{"Y"}).value();
    s = schedule(s).state;
    s = observe(s, Succeeded{"F"}).value();
    EXPECT_TRUE(finished(s));
}

} // namespace
