// Verdicts a user can trust (issue 11): recovery paths that run whole, a
// correction of the final task that finishes the job, only handled failures in
// I7's environment, the level rule across a team (abandoned work: abandon_test.cpp), the warnings
// and words around failures, minimal failure sets, and the smaller defects.
// The regression jobs live in models/regressions/ (every one verifies clean with
// both engines: tests/unit/spin_test.cpp and verify_test.cpp).
#include "regressions.hpp"
#include "run_support.hpp"
#include "test_util.hpp"

#include "cli/commands.hpp"
#include "cli/pictures.hpp"
#include "cli_run.hpp"

#include <hrcplan/scheduler.hpp>
#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/failure_sets.hpp>
#include <hrcplan/verify/pictures.hpp>
#include <hrcplan/verify/replay.hpp>
#include <hrcplan/verify/spin.hpp>
#include <hrcplan/verify/verify_job.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <map>
#include <regex>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

// the time each task's attempts succeeded, by task
std::multimap<std::string, double> succeeded(const Simulation& sim) {
    std::multimap<std::string, double> out;
    for (const auto& e : sim.events)
        if (e.kind == "succeeded")
            out.emplace(e.task, e.time);
    return out;
}

std::vector<double> starts_of(const Simulation& sim, const std::string& task) {
    std::vector<double> out;
    for (const auto& e : sim.events)
        if (e.kind == "start" && e.task == task)
            out.push_back(e.time);
    return out;
}

bool has_event(const Simulation& sim, const std::string& kind, const std::string& task) {
    return std::any_of(sim.events.begin(), sim.events.end(),
                       [&](const TraceEvent& e) { return e.kind == kind && e.task == task; });
}

// ------------------------------------------------------------ 2. whole paths

TEST(Recovery, EveryTaskOfADiamondRestorePathRunsBeforeTheRetry) {
    Job job = regression("recovery-shapes");
    SimulationScript script;
    script.failures["T1"] = {FailureKind::restorable};
    Simulation sim = simulate_ok(job, full_scenario(job), script);
    ASSERT_TRUE(sim.summary.finished) << sim.summary.blocked;
    auto done = succeeded(sim);
    auto retry = starts_of(sim, "T1");
    ASSERT_EQ(retry.size(), 2u);
    for (const char* t : {"T1.restore1.a", "T1.restore1.b", "T1.restore1.c", "T1.restore1.d"}) {
        ASSERT_EQ(done.count(t), 1u) << t << " did not run";
        EXPECT_LE(done.find(t)->second, retry[1]) << t << " ended after the retry started";
        EXPECT_FALSE(has_event(sim, "discarded", t)) << t;
    }
}

TEST(Recovery, BothEndsOfARestorePathRunBeforeTheRetry) {
    Job job = regression("recovery-shapes");
    SimulationScript script;
    script.failures["T2"] = {FailureKind::restorable};
    Simulation sim = simulate_ok(job, full_scenario(job), script);
    ASSERT_TRUE(sim.summary.finished);
    auto done = succeeded(sim);
    auto retry = starts_of(sim, "T2");
    ASSERT_EQ(retry.size(), 2u);
    for (const char* t : {"T2.restore1.x", "T2.restore1.y"}) {
        ASSERT_EQ(done.count(t), 1u) << t;
        EXPECT_LE(done.find(t)->second, retry[1]) << t;
    }
}

TEST(Recovery, BothEndsOfACorrectPathRunBeforeTheTasksThatNeededTheFailedOne) {
    Job job = regression("recovery-shapes");
    SimulationScript script;
    script.failures["T2"] = {FailureKind::non_restorable};
    Simulation sim = simulate_ok(job, full_scenario(job), script);
    ASSERT_TRUE(sim.summary.finished);
    auto done = succeeded(sim);
    auto t3 = starts_of(sim, "T3");
    ASSERT_EQ(t3.size(), 1u);
    for (const char* t : {"T2.correct1.m", "T2.correct1.n"}) {
        ASSERT_EQ(done.count(t), 1u) << t << " was skipped";
        EXPECT_LE(done.find(t)->second, t3[0]) << t;
    }
}

TEST(Recovery, TheExitsOfABlockAreTheTasksNoOtherTaskOfItNames) {
    Job job = regression("recovery-shapes");
    auto names = [&](BlockId b) {
        std::vector<std::string> out;
        for (TaskId x : job.block_exits(b))
            out.push_back(std::string(job.id(x)));
        return out;
    };
    EXPECT_EQ(names(job.restore_block(*job.find("T1"))), (std::vector<std::string>{"d"}));
    EXPECT_EQ(names(job.restore_block(*job.find("T2"))), (std::vector<std::string>{"x", "y"}));
    EXPECT_EQ(names(job.correct_block(*job.find("T2"))), (std::vector<std::string>{"m", "n"}));
}

// ------------------------------------------------------ 3. the final's correction

TEST(Recovery, ACorrectionOfTheFinalTaskFinishesTheJob) {
    Job job = regression("final-correct");
    SimulationScript script;
    script.failures["F"] = {FailureKind::non_restorable};
    Simulation sim = simulate_ok(job, full_scenario(job), script);
    ASSERT_TRUE(sim.summary.finished) << sim.summary.blocked;
    auto done = succeeded(sim);
    for (const char* t : {"F.correct1.f1", "F.correct1.f2", "F.correct1.f3"})
        EXPECT_EQ(done.count(t), 1u) << t;
    EXPECT_EQ(sim.events.back().kind, "finished");
    EXPECT_EQ(sim.events.back().description, "the correction of the final task is done");
    EXPECT_TRUE(finished(sim.final_state));
    // not a single point of failure, and the explorer's runs all finish
    for (const auto& p : verify::single_points_of_failure(job))
        EXPECT_NE(job.id(p.task), "F");
    EXPECT_FALSE(verify::explore(job, full_scenario(job)).violation);
}

TEST(Recovery, TheJobIsNotFinishedWhileOneExitOfTheFinalsCorrectionRemains) {
    Job job = regression("final-correct");
    State s = start(job, full_scenario(job)).value();
    s = schedule(s).state;
    s = observe(s, Succeeded{"A"}).value();
    s = schedule(s).state;
    s = observe(s, Failed{"F", FailureKind::non_restorable}).value();
    auto g = goals(s);
    ASSERT_EQ(g.size(), 2u); // f2 and f3, the exits
    auto sch = schedule(s);
    s = sch.state;
    ASSERT_FALSE(finished(s));
    s = observe(s, Succeeded{"F.correct1.f1"}).value();
    s = schedule(s).state;
    s = observe(s, Succeeded{"F.correct1.f2"}).value();
    EXPECT_FALSE(finished(s)); // f3 (an exit that names nothing) is still to do
    s = schedule(s).state;
    if (s.status(*find_node(s, "F.correct1.f3")) == Status::running)
        s = observe(s, Succeeded{"F.correct1.f3"}).value();
    EXPECT_TRUE(finished(s));
}

// ---------------------------------------------------- 4. handled failures only

TEST(Environment, ANonRestorableFailureIsHandledOnlyWithACorrectPathOrWhenTheJobCanDoWithout) {
    Job job = regression("mandatory-in-choice");
    State s = start(job, full_scenario(job)).value();
    s = schedule(s).state; // A on R, B on H
    ASSERT_EQ(s.status(*find_node(s, "A")), Status::running);
    ASSERT_EQ(s.status(*find_node(s, "B")), Status::running);
    EXPECT_TRUE(verify::handles_non_restorable(s, *find_node(s, "A")));  // B's way remains
    EXPECT_FALSE(verify::handles_non_restorable(s, *find_node(s, "B"))); // B2 needs B
    // I7 holds: the environment never fails B non-restorably ...
    auto r = verify::explore(job, full_scenario(job));
    EXPECT_FALSE(r.violation) << r.violation->message;
    // ... and the failure sets say what B's failure does
    auto fs = verify::minimal_failure_sets(job, full_scenario(job));
    bool b = false;
    for (const auto& set : fs.sets)
        b = b || (set.atoms.size() == 1 &&
                  set.atoms[0].kind == verify::FailureAtom::Kind::non_restorable &&
                  job.id(set.atoms[0].task) == "B");
    EXPECT_TRUE(b);
    // a task with a correct path is always handled
    Job fc = regression("final-correct");
    State t = start(fc, full_scenario(fc)).value();
    t = schedule(t).state;
    t = observe(t, Succeeded{"A"}).value();
    t = schedule(t).state;
    EXPECT_TRUE(verify::handles_non_restorable(t, *find_node(t, "F")));
}

TEST(Environment, TheLossOfABusyActorIsOneEventOfTheBudget) {
    // K = 2: one loss of the busy robot and one failure of the operator's task
    // together; the loss used to count twice (its task's failure and the loss)
    Job job = parse_ok("job \"x\"\nactor H human\nactor R robot optional\n"
                       "task A \"a\" by R\ntask B \"b\" by H\ntask C \"c\" by H\n"
                       "task F \"f\" by H after (A | C) & B final {\n  correct {\n    task k \"k\" "
                       "by H\n  }\n}\n");
    State s = start(job, full_scenario(job), StartOptions{2}).value();
    s = schedule(s).state;
    ASSERT_EQ(s.status(*find_node(s, "A")), Status::running);
    s = observe(s, ActorLost{"R"}).value();
    EXPECT_EQ(s.failures(), 1);
    EXPECT_EQ(s.loss_failures(), 1);
    // the explorer reaches the runs with the loss and one more failure
    verify::ExploreOptions eo;
    eo.max_failures = 2;
    auto two = verify::explore(job, full_scenario(job), eo);
    eo.max_failures = 1;
    auto one = verify::explore(job, full_scenario(job), eo);
    EXPECT_FALSE(two.violation) << two.violation->message;
    EXPECT_GT(two.states, one.states);
}

// ------------------------------------------------------------- 5. abandoned work

TEST(TeamLevelRule, TheExpertTakesTheExpertWayAndTheNoviceWayIsDiscarded) {
    Job job = regression("team");
    Scenario s = full_scenario(job); // Hexp at 2, Hnov at 1
    Simulation sim = simulate_ok(job, s);
    ASSERT_TRUE(sim.summary.finished);
    EXPECT_EQ(sim.summary.makespan, 4); // was 10: N on the novice, the expert waiting
    ASSERT_FALSE(sim.events.empty());
    EXPECT_EQ(sim.events[0].kind, "start");
    EXPECT_EQ(sim.events[0].task, "E");
    EXPECT_EQ(sim.events[0].actor, "Hexp");
    EXPECT_TRUE(has_event(sim, "discarded", "N"));
}

TEST(TeamLevelRule, TheNoviceIsToldWhyItWaits) {
    // the novice declared first, so that explain looks at the novice first
    Job job = parse_ok("job \"t\"\nactor Hnov human\nactor Hexp human levels 1..2\n"
                       "task N \"n\" by any human level 1 duration 9\ntask E \"e\" by any human "
                       "level 2 duration 3\n"
                       "task F \"f\" by any human after N | E final\n");
    State s = start(job, full_scenario(job)).value();
    EXPECT_FALSE(startable(s, *find_node(s, "N")));
    std::string why = explain(s, *find_node(s, "N"));
    EXPECT_EQ(why, "N waits: its equivalent E (level 2) goes first to operator Hexp at level 2, "
                   "who suits it better "
                   "than Hnov");
    auto sch = schedule(s);
    ASSERT_EQ(sch.assignments.size(), 1u);
    EXPECT_EQ(node_name(sch.state, sch.assignments[0].task), "E");
    EXPECT_EQ(sch.assignments[0].actor, *job.find_actor("Hexp"));
}

TEST(TeamLevelRule, ALowerLevelWayStillGoesAheadWhenNoBetterSuitedHumanIsFree) {
    Job job = regression("team");
    Scenario s = full_scenario(job);
    s.level[*job.find_actor("Hexp")] = 1; // nobody reaches level 2
    Simulation sim = simulate_ok(job, s);
    ASSERT_TRUE(sim.summary.finished);
    EXPECT_EQ(sim.events[0].task, "N");
}

TEST(TeamLevelRule, ATeamOfThreeMatchesTheWayToTheOperatorsLevel) {
    Job job = regression("team-of-three");
    struct Case {
        int a1, a2, a3;
        const char* way;
        const char* who;
    };
    for (Case c : {Case{1, 2, 3, "W3", "A3"}, Case{3, 1, 2, "W3", "A1"}, Case{1, 2, 1, "W2", "A2"},
                   Case{2, 1, 1, "W2", "A1"}, Case{1, 1, 1, "W1", "A1"}}) {
        Scenario s = full_scenario(job);
        s.level[*job.find_actor("A1")] = c.a1;
        s.level[*job.find_actor("A2")] = c.a2;
        s.level[*job.find_actor("A3")] = c.a3;
        Simulation sim = simulate_ok(job, s);
        ASSERT_TRUE(sim.summary.finished);
        EXPECT_EQ(sim.events[0].task, c.way) << c.a1 << c.a2 << c.a3;
        EXPECT_EQ(sim.events[0].actor, c.who) << c.a1 << c.a2 << c.a3;
        EXPECT_EQ(starts_of(sim, "W1").size() + starts_of(sim, "W2").size() +
                      starts_of(sim, "W3").size(),
                  1u);
    }
}

TEST(TeamLevelRule, AReopenedChoiceIsDecidedByTheLevelRuleNotByWritingOrder) {
    Job job = regression("reopen-level");
    Scenario s = full_scenario(job); // H at level 2
    SimulationScript script;
    script.failures["A"] = {FailureKind::non_restorable};
    Simulation sim = simulate_ok(job, s, script);
    ASSERT_TRUE(sim.summary.finished);
    EXPECT_EQ(starts_of(sim, "E").size(), 1u);
    EXPECT_TRUE(starts_of(sim, "N").empty());
    EXPECT_EQ(sim.summary.makespan, 5); // A fails at 2, E 2-4, F 4-5 (N first would end at 8)
    // the core: the choice is open again after the failure, not decided for N
    State st = start(job, s).value();
    st = schedule(st).state;
    st = observe(st, Failed{"A", FailureKind::non_restorable}).value();
    std::string choice = describe_choice(st, 0);
    EXPECT_NE(choice.find("is open again"), std::string::npos) << choice;
}

TEST(Simulate, ARunEndsBlockedAsSoonAsTheGoalsCannotBeReached) {
    Job job = parse_ok("job \"x\"\nactor H human\nactor R robot optional\nactor R2 robot\n"
                       "task A \"a\" by H duration 3\ntask B \"b\" by R2 duration 3\n"
                       "task F \"f\" by any robot after A & B final\n");
    SimulationScript script;
    script.losses.push_back({"R2", 1.0});
    Simulation sim = simulate_ok(job, full_scenario(job), script);
    ASSERT_FALSE(sim.summary.finished);
    EXPECT_EQ(sim.summary.makespan, 1); // not 3, when A would have ended
    EXPECT_NE(sim.summary.blocked.find("B needs R2 (absent)"), std::string::npos)
        << sim.summary.blocked;
    // with a join ahead, the run goes on
    script.joins.push_back({"R2", 5.0});
    Simulation back = simulate_ok(job, full_scenario(job), script);
    EXPECT_TRUE(back.summary.finished);
}

TEST(FailureSets, TheTextGroupsScenariosOnlyWhereTheReasonIsTheSame) {
    std::string path = (std::filesystem::temp_directory_path() /
                        ("hrcplan-group-" + std::to_string(::getpid()) + ".job"))
                           .string();
    std::ofstream(path)
        << "job \"optional\"\nactor H human\nactor H2 human optional\nactor R robot optional\n"
           "task A \"robot\" by R duration 4\ntask B \"hand\" by H duration 6\n"
           "task C \"h2\" by H2 duration 2\ntask D \"join\" by H after (A | B) & (C | B) duration "
           "1\n"
           "task F \"f\" by H after D final\n";
    auto r = cli_run({"verify", path, "--engine", "explore"});
    std::filesystem::remove(path);
    std::vector<std::string> b;
    std::istringstream lines(r.out);
    for (std::string l; std::getline(lines, l);)
        if (l.rfind("  {B fails}", 0) == 0)
            b.push_back(l);
    ASSERT_GE(b.size(), 2u) << r.out; // one reason names R absent, another H2 absent
    for (const auto& l : b)
        if (l.find("A needs R (absent)") != std::string::npos)
            EXPECT_EQ(l.find("without H2, H at level 1:"), std::string::npos)
                << l; // R is present there
}

// ------------------------------------------------- 7. failures said up front

TEST(Warnings, ARestorePathOnATaskWithoutRetriesIsWarnedAbout) {
    Job job =
        parse_ok("job \"x\"\nactor H human\nactor R robot\nactor R2 robot optional\n"
                 "task A \"a\" by R {\n  restore {\n    task h \"home\" by R\n  }\n}\n"
                 "task B \"b\" by any robot {\n  restore {\n    task h \"home\" by R\n  }\n}\n"
                 "task C \"c\" by R retries 1 {\n  restore {\n    task h \"home\" by R\n  }\n}\n"
                 "task F \"f\" by H after A & B & C final\n");
    auto d = verify::check_job(job);
    std::vector<std::string> messages;
    for (const auto& x : d.items())
        if (x.code == "restore-without-retries")
            messages.push_back(x.message);
    ASSERT_EQ(messages.size(), 2u); // A and B, not C
    EXPECT_NE(messages[0].find("the restore path of A can never run"), std::string::npos)
        << messages[0];
    EXPECT_NE(messages[1].find("runs only when its optional actor is lost"), std::string::npos)
        << messages[1];
}

TEST(Warnings, RunSaysWhenTheFailureBoundStopsARecovery) {
    Child c({binary(), "run", source_path("models/casing-assembly.job"), "--max-failures", "0"});
    // T4 has a retry and a restore path: the bound of 0 stops them
    for (const char* t : {"T1", "T2", "T3"})
        c.send(std::string("{\"event\":\"succeeded\",\"task\":\"") + t + "\"}");
    c.send("{\"event\":\"failed\",\"task\":\"T4\",\"kind\":\"restorable\"}");
    c.close_input();
    auto lines = c.lines();
    c.wait_exit();
    bool bound = false;
    for (const auto& l : lines) {
        auto j = nlohmann::json::parse(l);
        if (j["event"] == "failure_bound") {
            bound = true;
            EXPECT_NE(j["why"].get<std::string>().find("failure bound 0 is reached"),
                      std::string::npos);
        }
    }
    EXPECT_TRUE(bound);
}

TEST(Warnings, AFailurePastTheBoundSaysSo) {
    Job job = parse_ok(
        "job \"x\"\nactor H human\ntask A \"a\" by H retries 5\ntask F \"f\" by H after A final\n");
    SimulationScript script;
    script.failures["A"] = {FailureKind::restorable, FailureKind::restorable};
    Simulation sim = simulate_ok(job, full_scenario(job), script, StartOptions{1});
    std::vector<std::string> failed;
    for (const auto& e : sim.events)
        if (e.kind == "failed")
            failed.push_back(e.description);
    ASSERT_EQ(failed.size(), 2u);
    EXPECT_EQ(failed[0], "restorable failure");
    EXPECT_NE(failed[1].find("failure bound 1 reached"), std::string::npos) << failed[1];
    // a failure that nothing would have recovered says nothing of the bound
    Job plain = parse_ok(
        "job \"y\"\nactor H human\ntask A \"a\" by H retries 1\ntask B \"b\" by H after A\n"
        "task F \"f\" by H after B final\n");
    SimulationScript two;
    two.failures["A"] = {FailureKind::restorable};
    two.failures["B"] = {FailureKind::non_restorable};
    Simulation s2 = simulate_ok(plain, full_scenario(plain), two, StartOptions{1});
    for (const auto& e : s2.events)
        if (e.kind == "failed")
            EXPECT_EQ(e.description.find("failure bound"), std::string::npos)
                << e.task << ": " << e.description;
}

// ------------------------------------------------------- 8. minimal failure sets

std::vector<std::string> set_texts(const Job& job, const verify::FailureSetsResult& r) {
    std::vector<std::string> out;
    for (const auto& set : r.sets) {
        std::string t;
        for (const auto& a : set.atoms)
            t += (t.empty() ? "" : ", ") + verify::describe(job, a);
        out.push_back(t);
    }
    std::sort(out.begin(), out.end());
    return out;
}

TEST(FailureSets, TwoRestorableFailuresOfATaskWithOneRetryBlock) {
    Job job = parse_ok("job \"x\"\nactor H human\nactor R robot\ntask A \"a\" by R retries 1\n"
                       "task F \"f\" by H after A final\n");
    auto r = verify::minimal_failure_sets(job, full_scenario(job));
    ASSERT_TRUE(r.complete);
    EXPECT_EQ(set_texts(job, r), (std::vector<std::string>{
                                     "A non_restorable", "A restorable, A restorable", "F fails"}));
    // each set's run, replayed in the core, ends blocked
    for (const auto& set : r.sets) {
        auto rep = verify::replay_events(job, r.scenario, set.events, 2);
        EXPECT_TRUE(rep.fits);
        EXPECT_FALSE(rep.finished);
    }
}

TEST(FailureSets, TheLossOfAnOptionalActorAndAFailureTogether) {
    Job job = parse_ok(slurp(source_path("models/broken-runtime/failure-then-loss.job")));
    Scenario s = full_scenario(job);
    auto r = verify::minimal_failure_sets(job, s);
    auto texts = set_texts(job, r);
    bool pair = false;
    for (const auto& t : texts)
        pair = pair ||
               (t.find("T2 fails") != std::string::npos && t.find("R lost") != std::string::npos);
    EXPECT_TRUE(pair) << ::testing::PrintToString(texts);
    // minimal: no set holds another
    for (const auto& a : r.sets)
        for (const auto& b : r.sets)
            if (&a != &b)
                EXPECT_FALSE(
                    std::includes(a.atoms.begin(), a.atoms.end(), b.atoms.begin(), b.atoms.end()));
}

TEST(FailureSets, VerifyListsThemAsFindingsAndStrictMakesThemErrors) {
    std::string file = source_path("models/regressions/mandatory-in-choice.job");
    auto plain = cli_run({"verify", file, "--engine", "explore"});
    EXPECT_EQ(plain.code, 0) << plain.out;
    EXPECT_NE(plain.out.find("minimal failure sets"), std::string::npos);
    EXPECT_NE(plain.out.find("{B fails}"), std::string::npos) << plain.out;
    auto strict = cli_run({"verify", file, "--engine", "explore", "--strict"});
    EXPECT_EQ(strict.code, 1);
    auto js = cli_run({"verify", file, "--engine", "explore", "--json"});
    auto j = nlohmann::json::parse(js.out);
    ASSERT_TRUE(j["failure_sets"].is_array());
    bool b = false;
    for (const auto& set : j["failure_sets"])
        b = b || set["failures"] == nlohmann::json::array({"B fails"});
    EXPECT_TRUE(b) << j["failure_sets"].dump();
    EXPECT_TRUE(j["failure_sets_complete"].get<bool>());
    std::string page = (std::filesystem::temp_directory_path() /
                        ("hrcplan-sets-" + std::to_string(::getpid()) + ".html"))
                           .string();
    ASSERT_EQ(cli_run({"verify", file, "--engine", "explore", "--html", page}).code, 0);
    std::string html = slurp(page);
    std::filesystem::remove(page);
    auto table = html.find("<table id=\"failure-sets\">");
    ASSERT_NE(table, std::string::npos);
    // numbered, so that the graph's labels can name the set
    EXPECT_TRUE(std::regex_search(
        html.substr(table),
        std::regex(
            R"re(<tr id="failure-set-[0-9]+"><td class="num">[0-9]+</td><td>B fails</td>)re")));
}

// --------------------------------------------------------- 9. smaller defects

TEST(Defects, VerifyDoesNotSayTheEnginesAgreeWhenSpinDidNotRun) {
    if (verify::spin_missing())
        GTEST_SKIP() << *verify::spin_missing();
    // a recovery block inside a recovery block: beyond the Promela model
    std::string path = (std::filesystem::temp_directory_path() /
                        ("hrcplan-nested-" + std::to_string(::getpid()) + ".job"))
                           .string();
    std::ofstream(path) << "job \"nested\"\nactor H human\nactor R robot\n"
                           "task A \"a\" by R retries 1 {\n  restore {\n"
                           "    task h \"home\" by R retries 1 {\n      restore {\n        task k "
                           "\"key\" by H\n      }\n    }\n"
                           "  }\n}\ntask F \"f\" by H after A final\n";
    auto r = cli_run({"verify", path});
    std::filesystem::remove(path);
    EXPECT_EQ(r.out.find("explore and SPIN agree"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("only the explorer decided"), std::string::npos) << r.out;
}

// SPIN stopped part way (here pan's depth bound, as --max-time or its memory would)
// beside an explorer that finished decides nothing either way: the explorer's
// "holds" stands, whichever of SPIN's searches was cut
TEST(Defects, SpinStoppedPartWayDecidesNothingBesideACompleteExplorer) {
    if (verify::spin_missing())
        GTEST_SKIP() << *verify::spin_missing();
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    verify::VerifyOptions o;
    o.failure_sets = false;
    o.spin_max_depth = 6; // far below a run's length: pan stores states, then says so
    auto r = verify::verify_job(job, o);
    ASSERT_TRUE(r.spin);
    EXPECT_FALSE(r.spin->complete);
    EXPECT_GT(r.spin->states, 0u);
    EXPECT_TRUE(r.spin_ran);
    EXPECT_FALSE(r.spin_decided);
    EXPECT_FALSE(r.engines_compared);
    EXPECT_EQ(r.verdict, verify::Verdict::holds) << r.why;
    EXPECT_TRUE(r.ok);
    // and a SPIN that ran alone decides: incomplete
    verify::VerifyOptions alone = o;
    alone.explore = false;
    auto a = verify::verify_job(job, alone);
    EXPECT_TRUE(a.spin_decided);
    EXPECT_EQ(a.verdict, verify::Verdict::incomplete);
    EXPECT_FALSE(a.ok);
}

// the JSON says what each search established, not only that it found nothing
TEST(Defects, JsonResultsSayIncompleteForStoppedSearches) {
    const std::string file = source_path("models/figure-1.job");
    auto r = cli_run({"verify", file, "--engine", "explore", "--json", "--max-time", "0.001"});
    EXPECT_EQ(r.code, 1) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["result"], "incomplete");
    EXPECT_TRUE(j["engines_agree"].is_null()); // SPIN was not asked: nothing compared
    for (const auto& row : j["scenarios"]) {
        const auto& e = row["engines"]["explore"];
        EXPECT_EQ(e["result"], "incomplete") << e;
        EXPECT_FALSE(e["complete"].get<bool>());
    }
    auto done = cli_run({"verify", file, "--json"});
    EXPECT_EQ(done.code, 0) << done.out;
    auto d = nlohmann::json::parse(done.out);
    EXPECT_EQ(d["engines_agree"], true);
    EXPECT_EQ(d["spin"]["result"], "holds");
    EXPECT_EQ(d["spin"]["decided"], true);
    // figure-1 with the dead-task reduction: the counts were not compared
    EXPECT_TRUE(d["spin"]["states_agree"].is_null()) << d["spin"];
    for (const auto& row : d["scenarios"])
        EXPECT_EQ(row["engines"]["explore"]["result"], "holds");
    auto unreduced =
        nlohmann::json::parse(cli_run({"verify", file, "--json", "--no-reduction"}).out);
    EXPECT_EQ(unreduced["spin"]["states_agree"], true); // compared: SPIN's = explorer's + 2
    // a job SPIN cannot take (recovery inside recovery): it ran not at all, so it decided
    // nothing and compared nothing, alone or beside the explorer
    const std::string nested = (std::filesystem::temp_directory_path() /
                                ("hrcplan-nested-" + std::to_string(::getpid()) + ".job"))
                                   .string();
    std::ofstream(nested) << R"(job "nested"
actor H human
actor R robot
task A "a" by R {
  correct {
    task fix "fix" by R { correct { task hand "by hand" by H } }
  }
}
task F "f" by H after A final
)";
    for (const char* engine : {"both", "spin"}) {
        auto n = nlohmann::json::parse(
            cli_run({"verify", nested, "--json", "--no-reduction", "--engine", engine}).out);
        EXPECT_EQ(n["spin"]["decided"], false) << engine << n["spin"];
        EXPECT_TRUE(n["spin"]["states_agree"].is_null()) << engine << n["spin"];
        EXPECT_EQ(n["spin"]["result"], "incomplete") << engine;
        EXPECT_TRUE(n["engines_agree"].is_null()) << engine;
    }
}

TEST(Defects, ResumeRefusesAnotherScenarioThanTheJournals) {
    std::string journal = (std::filesystem::temp_directory_path() /
                           ("hrcplan-resume-level-" + std::to_string(::getpid()) + ".journal"))
                              .string();
    std::filesystem::remove(journal);
    std::string job = source_path("models/casing-assembly.job");
    {
        Child c({binary(), "run", job, "--journal", journal, "--level", "1"});
        c.send("{\"event\":\"succeeded\",\"task\":\"T1\"}");
        c.close_input();
        c.lines();
        ASSERT_EQ(c.wait_exit(), 0);
    }
    {
        Child c({binary(), "run", job, "--journal", journal, "--resume", "--level", "2"});
        c.close_input();
        auto lines = c.lines();
        EXPECT_EQ(c.wait_exit(), 2);
        EXPECT_TRUE(lines.empty()); // refused before anything ran
    }
    {
        Child c({binary(), "run", job, "--journal", journal, "--resume", "--level",
                 "1"}); // the same: fine
        c.close_input();
        auto lines = c.lines();
        EXPECT_EQ(c.wait_exit(), 0);
        ASSERT_FALSE(lines.empty());
        EXPECT_EQ(nlohmann::json::parse(lines[0])["event"], "resumed");
    }
    std::filesystem::remove(journal);
}

TEST(Defects, BlockingReasonsOnAVeryLongChainDoNotExhaustTheStack) {
    Job job = parse_ok(chain_job(200000, true));
    Scenario s = full_scenario(job);
    s.present[*job.find_actor("R")] = false;
    auto reasons = verify::blocking_reasons(job, s, verify::achievable_tasks(job, s));
    ASSERT_EQ(reasons.size(), 1u);
    EXPECT_NE(reasons[0].find("T0"), std::string::npos);
    State st = start(job, s).value();
    auto why = blocked(st);
    ASSERT_TRUE(why);
    EXPECT_NE(why->find("T0 needs R (absent)"), std::string::npos);
}

TEST(Defects, TheReportsCounterexampleGraphShowsTheLostRobotsTaskAsFailed) {
    std::string page = (std::filesystem::temp_directory_path() /
                        ("hrcplan-lost-" + std::to_string(::getpid()) + ".html"))
                           .string();
    auto r = cli_run({"verify", source_path("models/broken-runtime/failure-then-loss.job"),
                      "--engine", "explore", "--html", page});
    ASSERT_EQ(r.code, 1);
    std::string html = slurp(page);
    std::filesystem::remove(page);
    // the counterexample: T2 fails beyond repair, T3 starts on R, R is lost while T3 runs
    auto cex = html.find("actor_lost(R)");
    ASSERT_NE(cex, std::string::npos);
    auto graph = html.find("<svg", cex);
    ASSERT_NE(graph, std::string::npos);
    auto t3 = html.find("<title>T3</title>", graph);
    ASSERT_NE(t3, std::string::npos);
    auto fill = html.find("fill=\"", t3);
    ASSERT_NE(fill, std::string::npos);
    EXPECT_EQ(html.substr(fill + 6, 7), "#f4a3a3")
        << html.substr(t3, 400); // failed, not running (#fff3b0)
}

} // namespace
