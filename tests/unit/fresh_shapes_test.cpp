// Issue 24: wrong results a new user found on fresh job shapes, each pinned by its
// minimal example: schedules with work nothing needs, a level drop that abandoned
// the running task, a level rule that waited for someone else's task, a replay
// that accepted useless work, and the messages that misled.
#include "cli_run.hpp"
#include "run_support.hpp"
#include "test_util.hpp"

#include <hrcplan/scheduler.hpp>
#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/replay.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <unistd.h>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

std::vector<verify::TraceEntry> as_trace(const verify::ScheduleResult& r) {
    std::vector<verify::TraceEntry> trace;
    for (const auto& t : r.schedule)
        trace.push_back({t.task, t.actor, t.start, t.end, trace.size() + 1});
    return trace;
}

// a run of the core as a trace: each task that succeeded, from its start
std::vector<verify::TraceEntry> done_tasks(const Job& job, const Simulation& sim) {
    std::vector<verify::TraceEntry> run;
    std::map<std::string, std::pair<double, ActorId>> begun;
    for (const auto& e : sim.events) {
        if (e.kind == "start")
            begun[e.task] = {e.time, *job.find_actor(e.actor)};
        else if (e.kind == "succeeded")
            run.push_back({*job.find(e.task), begun[e.task].second, begun[e.task].first, e.time,
                           run.size() + 1});
    }
    return run;
}

std::string rules_of(const verify::TraceVerdict& v) {
    std::string out;
    for (const auto& x : v.violations)
        out += std::string(verify::to_string(x.rule)) + ": " + x.message + "\n";
    return out;
}

State started(const Job& job, const Scenario& s) {
    auto r = start(job, s);
    EXPECT_TRUE(r.ok());
    return schedule(r.value()).state;
}

State must(Result<State> r) {
    if (!r.ok())
        throw std::runtime_error("the event did not fit: " + r.error().message);
    return std::move(r).value();
}

NodeId node(const Job& job, const char* id) {
    return *job.find(id);
}

std::string write_temp(const std::string& name, const std::string& text) {
    auto path = std::filesystem::temp_directory_path() /
                ("hrcplan-fresh-" + std::to_string(getpid()) + "-" + name);
    std::ofstream(path) << text;
    return path.string();
}

// 1. `schedule` printed `A 0-2 R, B 0-1 H, F 1-2 H` for F after A | B, which replay
// refused (two equivalent paths): the plan now holds no work nothing needs.
TEST(FreshShapes, EveryScheduleIsOneBothReplayCheckersAccept) {
    Job job = parse_ok("job \"alt\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R duration 2\ntask B \"b\" by H\n"
                       "task F \"final\" by H after A | B final\n");
    const Scenario s = full_scenario(job);
    for (bool optimal : {false, true}) {
        verify::ScheduleOptions o;
        o.optimal = optimal;
        auto r = verify::z3_schedule(job, s, o);
        ASSERT_TRUE(r.feasible);
        auto trace = as_trace(r);
        auto direct = verify::check_trace(job, s, trace);
        auto z3 = verify::z3_check_trace(job, s, trace);
        EXPECT_TRUE(direct.valid()) << rules_of(direct);
        EXPECT_TRUE(z3.valid()) << rules_of(z3);
        int alternatives = 0;
        for (const auto& t : r.schedule)
            alternatives += t.task == node(job, "A") || t.task == node(job, "B");
        EXPECT_EQ(alternatives, 1) << "optimal " << optimal;
        if (optimal)
            EXPECT_DOUBLE_EQ(r.makespan, 2); // B 0-1, F 1-2
    }
}

// The third review: for X after A | B, F after X & B, the minimum makespan 4 needs
// A (0-1) so that X can start at 1, while B runs for F. replay called that two
// equivalent paths (without A the done set is still a plan, as a set), so the
// optimum `schedule --optimal` proved was a schedule replay refused. The rule is
// now about the schedule: without A, X at 1 starts before A | B holds.
TEST(FreshShapes, AnAlternativeThatLetsADependentStartEarlierIsNotWasted) {
    Job job = parse_ok("job \"j31\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R duration 1\ntask B \"b\" by H duration 3\n"
                       "task X \"x\" by R after A | B duration 1\n"
                       "task F \"f\" by H after X & B final\n");
    const Scenario s = full_scenario(job);
    verify::ScheduleOptions o;
    o.optimal = true;
    auto r = verify::z3_schedule(job, s, o);
    ASSERT_TRUE(r.feasible);
    EXPECT_DOUBLE_EQ(r.makespan, 4);
    auto trace = as_trace(r);
    EXPECT_TRUE(verify::check_trace(job, s, trace).valid())
        << rules_of(verify::check_trace(job, s, trace));
    EXPECT_TRUE(verify::z3_check_trace(job, s, trace).valid())
        << rules_of(verify::z3_check_trace(job, s, trace));
    // the same work with X after B instead: A then is for nothing, by both checkers
    const ActorId h = *job.find_actor("H"), rb = *job.find_actor("R");
    std::vector<verify::TraceEntry> late{{node(job, "A"), rb, 0, 1, 1},
                                         {node(job, "B"), h, 0, 3, 2},
                                         {node(job, "X"), rb, 3, 4, 3},
                                         {node(job, "F"), h, 4, 5, 4}};
    for (const auto& v :
         {verify::check_trace(job, s, late), verify::z3_check_trace(job, s, late)}) {
        ASSERT_EQ(v.violations.size(), 1u) << rules_of(v);
        EXPECT_EQ(v.violations[0].rule, verify::Rule::alternatives) << rules_of(v);
    }
}

// The third review's j14: X after A | B, F after X & (B | C); the core's own run
// (A 0-1, X 1-2, B 1-3, F 3-4: A decides X's choice, F's still needs B) and
// Z3's schedules are accepted by both checkers.
TEST(FreshShapes, TheCoresRunWhereATaskIsNamedByTwoChoicesIsAccepted) {
    Job job = parse_ok("job \"j14\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R duration 1\ntask B \"b\" by H duration 2\n"
                       "task C \"c\" by H duration 1\n"
                       "task X \"x\" by R after A | B duration 1\n"
                       "task F \"f\" by H after X & (B | C) final\n");
    const Scenario s = full_scenario(job);
    for (bool optimal : {false, true}) {
        verify::ScheduleOptions o;
        o.optimal = optimal;
        auto r = verify::z3_schedule(job, s, o);
        ASSERT_TRUE(r.feasible);
        auto trace = as_trace(r);
        EXPECT_TRUE(verify::check_trace(job, s, trace).valid())
            << rules_of(verify::check_trace(job, s, trace));
        EXPECT_TRUE(verify::z3_check_trace(job, s, trace).valid())
            << rules_of(verify::z3_check_trace(job, s, trace));
        if (optimal)
            EXPECT_DOUBLE_EQ(r.makespan, 3);
    }
    auto sim = simulate(job, s, {});
    ASSERT_TRUE(sim.ok());
    std::vector<verify::TraceEntry> run = done_tasks(job, sim.value());
    ASSERT_EQ(run.size(), 4u);
    EXPECT_TRUE(verify::check_trace(job, s, run).valid())
        << rules_of(verify::check_trace(job, s, run));
    EXPECT_TRUE(verify::z3_check_trace(job, s, run).valid())
        << rules_of(verify::z3_check_trace(job, s, run));
}

// The fourth review: in D after (A | B) & (B | C) with two operators, A and B start
// together and B alone does for both choices. The core cannot foresee it at A's
// start (I1 holds: A was needed then); replay calls the run's A redundant, by both
// checkers, and Z3's schedules do B alone (docs/cli.md: which runs of the core pass).
TEST(FreshShapes, ATaskNamedTwiceInOneFormulaMakesTheCoresRunRedundantAndReplaySaysSo) {
    Job job = parse_ok("job \"x15b\"\nactor H1 human\nactor H2 human\n"
                       "task A \"a\" by any human\ntask B \"b\" by any human\n"
                       "task C \"c\" by any human\n"
                       "task D \"d\" by any human after (A | B) & (B | C) final\n");
    const Scenario s = full_scenario(job);
    auto sim = simulate(job, s, {});
    ASSERT_TRUE(sim.ok());
    std::vector<verify::TraceEntry> run = done_tasks(job, sim.value());
    ASSERT_EQ(run.size(), 3u); // A, B, D
    for (const auto& v : {verify::check_trace(job, s, run), verify::z3_check_trace(job, s, run)}) {
        ASSERT_EQ(v.violations.size(), 1u) << rules_of(v);
        EXPECT_EQ(v.violations[0].rule, verify::Rule::alternatives) << rules_of(v);
    }
    for (bool optimal : {false, true}) {
        verify::ScheduleOptions o;
        o.optimal = optimal;
        auto r = verify::z3_schedule(job, s, o);
        ASSERT_TRUE(r.feasible);
        EXPECT_EQ(r.schedule.size(), 2u); // B, D
        EXPECT_TRUE(verify::check_trace(job, s, as_trace(r)).valid());
    }
}

TEST(FreshShapes, ScheduleOnTheCommandLineListsOnlyTheChosenAlternative) {
    std::string path = write_temp("alt.job", "job \"alt\"\nactor H human\nactor R robot\n"
                                             "task A \"a\" by R duration 2\ntask B \"b\" by H\n"
                                             "task F \"final\" by H after A | B final\n");
    auto r = cli_run({"schedule", path, "--optimal", "--json"});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out.find("\"A\""), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\"B\""), std::string::npos) << r.out;
    std::filesystem::remove(path);
}

// The review of issue 24's fixes: `schedule --optimal` gave no reason for an
// infeasible scenario (z3::optimize has no unsat core), and its JSON lacked
// online_makespan.
TEST(FreshShapes, AnInfeasibleOptimalScheduleSaysWhy) {
    std::string path =
        write_temp("none.job", "job \"m\"\nactor H human\nactor R robot optional\n"
                               "task A \"a\" by R\ntask F \"f\" by H after A final\n");
    for (bool optimal : {false, true}) {
        std::vector<std::string> args{"schedule", path, "--without", "R"};
        if (optimal)
            args.push_back("--optimal");
        auto text = cli_run(args);
        EXPECT_EQ(text.code, 1);
        EXPECT_NE(text.out.find("no schedule: A needs R (absent)"), std::string::npos) << text.out;
        args.push_back("--json");
        auto j = nlohmann::json::parse(cli_run(args).out);
        EXPECT_FALSE(j["feasible"].get<bool>());
        EXPECT_FALSE(j["why"].empty()) << j.dump();
        ASSERT_TRUE(j.contains("online_makespan"));
        EXPECT_TRUE(j["online_makespan"].is_null());
    }
    std::filesystem::remove(path);
}

// The review: replay rounded times to thousandths, so F starting at 0.9996 on
// the robot that ran A until 1 was valid.
TEST(FreshShapes, ReplayRefusesTimesFinerThanThousandths) {
    std::string job = write_temp("d.job", "job \"d\"\nactor R robot\ntask A \"a\" by R duration 1\n"
                                          "task F \"f\" by R after A duration 1 final\n");
    std::string fine = write_temp("fine.trace", "0 1 R A\n0.9996 1.9996 R F\n");
    std::string json =
        write_temp("fine.jsonl", "{\"event\":\"start\",\"time\":0,\"task\":\"A\",\"actor\":\"R\"}\n"
                                 "{\"event\":\"succeeded\",\"time\":1.0004,\"task\":\"A\"}\n");
    std::string whole = write_temp("whole.trace", "0 1 R A\n1 2 R F\n");
    auto r = cli_run({"replay", job, fine});
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE((r.out + r.err).find("the time 0.9996 is not a whole number of thousandths"),
              std::string::npos)
        << r.out << r.err;
    auto k = cli_run({"replay", job, json});
    EXPECT_EQ(k.code, 1);
    EXPECT_NE((k.out + k.err).find("the time 1.0004 is not a whole number of thousandths"),
              std::string::npos)
        << k.out << k.err;
    EXPECT_EQ(cli_run({"replay", job, whole}).code, 0);
    for (const auto& p : {job, fine, json, whole})
        std::filesystem::remove(p);
}

// 2 and 5. The docs decide that a task keeps running when its operator's level
// drops below it; the core abandoned E, started N and refused `succeeded E`.
TEST(FreshShapes, ALevelDropKeepsTheRunningTaskRunning) {
    Job job = parse_ok("job \"drop\"\nactor H human levels 1..2\nactor R robot\n"
                       "task E \"expert way\" by H level 2 duration 2\n"
                       "task N \"novice way\" by H duration 5\n"
                       "task G \"robot\" by R after E | N\n"
                       "task F \"final\" by H after G final\n");
    State s = started(job, full_scenario(job));
    ASSERT_EQ(s.status(node(job, "E")), Status::running);
    auto dropped = observe_effects(s, LevelChanged{"H", 1});
    ASSERT_TRUE(dropped.ok());
    EXPECT_TRUE(dropped.value().effects.abandoned.empty());
    s = schedule(dropped.value().state).state;
    EXPECT_EQ(s.status(node(job, "E")), Status::running);
    EXPECT_EQ(s.status(node(job, "N")), Status::pending);
    EXPECT_FALSE(blocked(s)) << *blocked(s);
    s = schedule(must(observe(s, Succeeded{"E"}))).state;
    EXPECT_EQ(s.status(node(job, "G")), Status::running);
    s = schedule(must(observe(s, Succeeded{"G"}))).state;
    s = schedule(must(observe(s, Succeeded{"F"}))).state;
    EXPECT_TRUE(finished(s));
    EXPECT_EQ(s.status(node(job, "N")), Status::pending); // never started: discarded
}

// 2 and 5 as the issue ran them: `hrcplan run` on the line protocol.
TEST(FreshShapes, RunKeepsTheTaskWhoseOperatorsLevelDroppedAndFinishes) {
    std::string path =
        write_temp("drop.job", "job \"drop\"\nactor H human levels 1..2\nactor R robot\n"
                               "task E \"expert way\" by H level 2 duration 2\n"
                               "task N \"novice way\" by H duration 5\n"
                               "task G \"robot\" by R after E | N\n"
                               "task F \"final\" by H after G final\n");
    Child c({binary(), "run", path});
    c.send(R"({"event":"level_changed","human":"H","level":1})");
    c.send(R"({"event":"succeeded","task":"E"})");
    c.send(R"({"event":"succeeded","task":"G"})");
    c.send(R"({"event":"succeeded","task":"F"})");
    c.close_input();
    auto lines = c.lines();
    EXPECT_EQ(c.wait_exit(), 0);
    std::vector<std::string> events, started;
    for (const auto& l : lines) {
        auto j = nlohmann::json::parse(l);
        events.push_back(j.value("event", ""));
        if (j.value("event", "") == "start")
            started.push_back(j.value("task", ""));
    }
    auto count = [&](const char* kind) { return std::count(events.begin(), events.end(), kind); };
    EXPECT_EQ(count("abandoned"), 0);
    EXPECT_EQ(count("blocked"), 0);
    EXPECT_EQ(count("error"), 0);
    EXPECT_EQ(count("finished"), 1);
    EXPECT_EQ(started, (std::vector<std::string>{"E", "G", "F"}));
    std::filesystem::remove(path);
}

// The review: `run` exited 0 on a run that ended blocked (cli.md: 1, as simulate).
TEST(FreshShapes, ARunThatEndsBlockedIsExitOne) {
    std::string path = write_temp("single.job", "job \"single\"\nactor R robot\n"
                                                "task F \"f\" by R final\n");
    Child blocked_run({binary(), "run", path});
    blocked_run.send(R"({"event":"failed","task":"F","kind":"non_restorable"})");
    blocked_run.close_input();
    auto lines = blocked_run.lines();
    EXPECT_EQ(blocked_run.wait_exit(), 1);
    ASSERT_FALSE(lines.empty());
    EXPECT_EQ(nlohmann::json::parse(lines.back())["event"], "blocked");
    Child part_way({binary(), "run", path}); // left part way: 0, --resume goes on
    part_way.close_input();
    (void)part_way.lines();
    EXPECT_EQ(part_way.wait_exit(), 0);
    Child done({binary(), "run", path});
    done.send(R"({"event":"succeeded","task":"F"})");
    done.close_input();
    (void)done.lines();
    EXPECT_EQ(done.wait_exit(), 0);
    std::filesystem::remove(path);
}

// Issue 25's leftovers in simulate: times and counts are decimal only.
TEST(FreshShapes, SimulateTakesDecimalTimesAndCountsOnly) {
    const std::string path = source_path("models/casing-assembly.job");
    EXPECT_EQ(cli_run({"simulate", path, "--lose", "R@0x10"}).code, 2);
    EXPECT_EQ(cli_run({"simulate", path, "--join", "R@inf"}).code, 2);
    EXPECT_EQ(cli_run({"simulate", path, "--max-failures", "0x10"}).code, 2);
    EXPECT_EQ(cli_run({"simulate", path, "--max-failures", "16"}).code, 0);
}

// 5. With no other way, the run said `blocked` while the task that unblocks it ran.
TEST(FreshShapes, ARunIsNotBlockedWhileTheTaskThatUnblocksItRuns) {
    Job job = parse_ok("job \"only\"\nactor H human levels 1..2\n"
                       "task E \"expert way\" by H level 2 duration 2 retries 1\n"
                       "task F \"final\" by H after E final\n");
    State s = started(job, full_scenario(job));
    s = schedule(must(observe(s, LevelChanged{"H", 1}))).state;
    EXPECT_FALSE(blocked(s)) << *blocked(s);
    EXPECT_TRUE(final_achievable(s));
    s = schedule(must(observe(s, Succeeded{"E"}))).state;
    EXPECT_EQ(s.status(node(job, "F")), Status::running);
    // a retry after a failure needs level 2 again: then it is blocked
    State failed =
        schedule(must(observe(started(job, full_scenario(job)), LevelChanged{"H", 1}))).state;
    failed = schedule(must(observe(failed, Failed{"E", FailureKind::restorable}))).state;
    ASSERT_TRUE(blocked(failed));
    EXPECT_NE(blocked(failed)->find("E needs level 2"), std::string::npos) << *blocked(failed);
}

// 3. Ann at level 2 idled from 0 to 10 for E, which only Bob may take.
TEST(FreshShapes, TheLevelRuleWeighsOnlyAlternativesTheOperatorCanTake) {
    Job job = parse_ok("job \"team\"\nactor Ann human levels 1..2\nactor Bob human levels 1..2\n"
                       "task L \"l\" by Bob duration 10\ntask N \"n\" by Ann duration 2\n"
                       "task E \"e\" by Bob level 2 duration 2\n"
                       "task F \"f\" by any human after (N | E) & L final\n");
    Scenario top = full_scenario(job); // both at level 2
    auto sim = simulate(job, top, {});
    ASSERT_TRUE(sim.ok());
    EXPECT_TRUE(sim.value().summary.finished);
    EXPECT_DOUBLE_EQ(sim.value().summary.makespan, 11);
    State s = started(job, top);
    EXPECT_EQ(s.status(node(job, "N")), Status::running); // at 0, on Ann
    // an `any human` equivalent Ann could take still holds her back
    Job any = parse_ok("job \"team\"\nactor Ann human levels 1..2\nactor Bob human levels 1..2\n"
                       "task L \"l\" by Bob duration 10\ntask N \"n\" by Ann duration 2\n"
                       "task E \"e\" by any human level 2 duration 2\n"
                       "task F \"f\" by any human after (N | E) & L final\n");
    State t = started(any, full_scenario(any));
    EXPECT_EQ(t.status(node(any, "N")), Status::pending);
    EXPECT_EQ(t.status(node(any, "E")), Status::running);
}

// 3, in the verifier: the explorer's I5 check weighs the same equivalents as the
// core's rule, so the job where Ann does N at once verifies (with E counted for
// Ann the check would call her start of N a level-rule violation).
TEST(FreshShapes, TheExplorersLevelRuleCheckWeighsOnlyWhatTheOperatorCanTake) {
    Job job = parse_ok("job \"team\"\nactor Ann human levels 1..2\nactor Bob human levels 1..2\n"
                       "task L \"l\" by Bob duration 10\ntask N \"n\" by Ann duration 2\n"
                       "task E \"e\" by Bob level 2 duration 2\n"
                       "task F \"f\" by any human after (N | E) & L final\n");
    for (const Scenario& s : scenario_space(job)) {
        auto r = verify::explore(job, s);
        EXPECT_TRUE(r.complete);
        EXPECT_FALSE(r.violation) << describe(job, s) << ": " << r.violation->message;
    }
}

// 4. replay called a trace valid that ran Q, which no route from the final task needs.
TEST(FreshShapes, ReplayRefusesWorkNoRouteFromTheFinalTaskNeeds) {
    Job job = parse_ok("job \"waste\"\nactor H human\n"
                       "task A \"a\" by H\ntask Q \"q\" by H\n"
                       "task F \"final\" by H after A final\n");
    const Scenario s = full_scenario(job);
    std::vector<verify::TraceEntry> trace{
        {node(job, "A"), 0, 0, 1, 1}, {node(job, "F"), 0, 1, 2, 2}, {node(job, "Q"), 0, 2, 3, 3}};
    for (const auto& v :
         {verify::check_trace(job, s, trace), verify::z3_check_trace(job, s, trace)}) {
        ASSERT_EQ(v.violations.size(), 1u) << rules_of(v);
        EXPECT_EQ(v.violations[0].rule, verify::Rule::unneeded);
        EXPECT_EQ(v.violations[0].tasks, std::vector<TaskId>{node(job, "Q")});
        EXPECT_NE(v.violations[0].message.find("no route from the final task F needs it"),
                  std::string::npos)
            << v.violations[0].message;
    }
    trace.pop_back();
    EXPECT_TRUE(verify::check_trace(job, s, trace).valid());
    EXPECT_TRUE(verify::z3_check_trace(job, s, trace).valid());
    // the second review: on a route, but after the final task started
    Job free = parse_ok("job \"free\"\nactor H human\ntask A \"a\" by H\n"
                        "task F \"final\" by H after A | true final\n");
    std::vector<verify::TraceEntry> late{{node(free, "F"), 0, 0, 1, 1},
                                         {node(free, "A"), 0, 1, 2, 2}};
    for (const auto& v : {verify::check_trace(free, full_scenario(free), late),
                          verify::z3_check_trace(free, full_scenario(free), late)}) {
        ASSERT_EQ(v.violations.size(), 1u) << rules_of(v);
        EXPECT_EQ(v.violations[0].rule, verify::Rule::unneeded);
        EXPECT_NE(v.violations[0].message.find("nothing needs work that ends after it"),
                  std::string::npos)
            << v.violations[0].message;
    }
}

// 6. `--fail A=restorable --fail A=non_restorable` kept only the last.
TEST(FreshShapes, AFailGivenTwiceForATaskAppendsInOrder) {
    const std::string path = source_path("models/figure-1.job");
    auto twice =
        cli_run({"simulate", path, "--fail", "T1=restorable", "--fail", "T1=non_restorable"});
    auto once = cli_run({"simulate", path, "--fail", "T1=restorable,non_restorable"});
    auto last = cli_run({"simulate", path, "--fail", "T1=non_restorable"});
    EXPECT_EQ(twice.code, once.code);
    EXPECT_EQ(twice.out, once.out);
    EXPECT_NE(twice.out, last.out);
}

// 7. `simulate --without R` on a job blocked at time 0 said `H: absent`.
TEST(FreshShapes, APresentHumanIsNotCalledAbsentWhenTheRunBlocksAtZero) {
    std::string path =
        write_temp("zero.job", "job \"zero\"\nactor H human\nactor R robot optional\n"
                               "task A \"a\" by R\n"
                               "task F \"final\" by H after A final\n");
    auto r = cli_run({"simulate", path, "--without", "R"});
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.out.find("blocked at 0"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("  R:    absent"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("  H:    absent"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("  H:    0 tasks"), std::string::npos) << r.out;
    std::filesystem::remove(path);
}

// 8. `the choice A | true of F was decided for true when true was done`.
TEST(FreshShapes, AChoiceThatHoldsWithoutTasksIsSaidInWords) {
    Job job = parse_ok("job \"free\"\nactor H human\n"
                       "task A \"a\" by H\ntask F \"final\" by H after A | true final\n");
    State s = started(job, full_scenario(job));
    EXPECT_EQ(explain(s, node(job, "A")),
              "A is discarded: it is not needed: F's precedence A | true holds without it");
    EXPECT_EQ(describe_choice(s, 0), "the choice A | true of F is decided for true: it holds "
                                     "without any task");
}

} // namespace
