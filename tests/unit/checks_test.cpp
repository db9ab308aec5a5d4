#include "cli_run.hpp"
#include "stations.hpp"
#include "test_util.hpp"

#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/relevance.hpp>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

Scenario scenario(const Job& job, std::vector<std::string> absent,
                  std::vector<std::pair<std::string, int>> levels) {
    Scenario s = full_scenario(job);
    for (const auto& a : absent)
        s.present[*job.find_actor(a)] = false;
    for (const auto& [a, l] : levels)
        s.level[*job.find_actor(a)] = l;
    return s;
}

TEST(Scenario, SpaceIsEnumeratedRichestFirst) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    auto space = scenario_space(job);
    ASSERT_EQ(space.size(), 4u);
    EXPECT_EQ(scenario_space_size(job), 4u);
    EXPECT_EQ(describe(job, space[0]), "H at level 2");
    EXPECT_EQ(describe(job, space[1]), "without R, H at level 2");
    EXPECT_EQ(describe(job, space[2]), "H at level 1");
    EXPECT_EQ(describe(job, space[3]), "without R, H at level 1");
    for (const auto& s : space)
        EXPECT_TRUE(in_space(job, s));
}

TEST(Scenario, AdmissibilityAndReasons) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    Scenario novice_alone = scenario(job, {"R"}, {{"H", 1}});
    EXPECT_FALSE(admissible(job, *job.find("T14"), novice_alone));
    EXPECT_EQ(inadmissible_reason(job, *job.find("T14"), novice_alone), "T14 needs level 2");
    EXPECT_EQ(inadmissible_reason(job, *job.find("T3"), novice_alone), "T3 needs R (absent)");
    EXPECT_TRUE(admissible(job, *job.find("T10"), novice_alone));
    EXPECT_EQ(inadmissible_reason(job, *job.find("T10"), novice_alone), "");
}

TEST(Scenario, Dominance) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    Scenario full = full_scenario(job);
    Scenario poor = scenario(job, {"R"}, {{"H", 1}});
    EXPECT_TRUE(dominated_by(job, poor, full));
    EXPECT_FALSE(dominated_by(job, full, poor));
    EXPECT_TRUE(dominated_by(job, full, full));
}

TEST(Feasibility, AchievableIsTheFixpoint) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    auto ok = verify::achievable_tasks(job, scenario(job, {"R"}, {{"H", 1}}));
    EXPECT_FALSE(ok[*job.find("T3")]);
    EXPECT_FALSE(ok[*job.find("T6")]);
    EXPECT_TRUE(ok[*job.find("T9")]);
    EXPECT_TRUE(ok[*job.find("T10")]); // through T9
    EXPECT_FALSE(ok[*job.find("T14")]);
    EXPECT_TRUE(ok[*job.find("T15")]);
}

TEST(Feasibility, InfeasibleScenariosAreNamedWithReasons) {
    Job job = parse_ok(slurp(source_path("models/broken/infeasible-two-classes.job")));
    auto classes = verify::infeasible_scenarios(job);
    ASSERT_EQ(classes.size(), 2u);
    EXPECT_EQ(describe(job, classes[0].scenario), "without Bob, R, Ann at level 2");
    EXPECT_EQ(classes[0].why,
              (std::vector<std::string>{"T2 needs R (absent)", "T4 needs Bob (absent)"}));
    EXPECT_TRUE(classes[0].has_lower);
    EXPECT_EQ(describe(job, classes[1].scenario), "without Bob, Ann at level 1");
    EXPECT_EQ(classes[1].why,
              (std::vector<std::string>{"T3 needs level 2", "T4 needs Bob (absent)"}));
    // every scenario below a class is infeasible, every other one feasible
    for (const auto& s : scenario_space(job)) {
        bool in_class = false;
        for (const auto& c : classes)
            in_class = in_class || dominated_by(job, s, c.scenario);
        EXPECT_EQ(verify::feasible(job, s), !in_class) << describe(job, s);
    }
}

TEST(Feasibility, TheIssuesExampleWording) {
    Job job = parse_ok(
        "job \"x\"\nactor H human levels 1..3\nactor R robot optional\n"
        "task B \"b\" by R\ntask C \"c\" by H level 3\ntask F \"f\" by H after B | C final\n");
    auto d = verify::check_job(job);
    ASSERT_EQ(d.error_count(), 1u);
    EXPECT_EQ(d.items()[0].message,
              "scenario without R, H at level 2 (and any with fewer actors or lower levels): "
              "final task F cannot be reached: B needs R (absent); C needs level 3; by the rules F "
              "comes after B | C, "
              "the final task F must be done (Z3's unsat core)");
}

TEST(Checks, UnreachableTasksWarn) {
    Job job = parse_ok("job \"x\"\nactor H human\ntask A \"a\" by H\ntask B \"b\" by H after A\n"
                       "task C \"c\" by H after A final\n");
    EXPECT_EQ(verify::unreachable_tasks(job), (std::vector<TaskId>{1}));
    auto d = verify::check_job(job);
    EXPECT_EQ(codes(d), (std::vector<std::string>{"unreachable"}));
    EXPECT_EQ(d.items()[0].severity, Severity::warning);
}

TEST(Checks, RobotLevelWarns) {
    auto r = parse_job("job \"x\"\nactor R robot\ntask A \"a\" by R level 2 final\n");
    ASSERT_TRUE(r.job);
    EXPECT_EQ(codes(r.diagnostics), (std::vector<std::string>{"robot-level"}));
}

TEST(Checks, RecoveryPathMustBeAdmissibleWhereItsTaskRuns) {
    Job job = parse_ok(slurp(source_path("models/broken/recovery-inadmissible.job")));
    auto d = verify::check_job(job);
    EXPECT_EQ(codes(d), (std::vector<std::string>{"recovery-inadmissible"}));
    // a robot task whose recovery needs that same robot is fine: R is there whenever the task runs
    Job ok = parse_ok(slurp(source_path("models/casing-assembly.job")));
    EXPECT_FALSE(verify::check_job(ok).has_errors());
}

// A `|` inside a block is a choice like any other: an inadmissible alternative does
// not stop the block while another can run (found by a review: check said error,
// verify and simulate ran the block to its end). Both alternatives out: an error.
// Issue 32: a block with several exits runs to its end only when every exit can
// run (the task it serves waits for all of them); one unrunnable exit is enough
// for recovery-inadmissible, whichever exit it is.
TEST(Checks, ARecoveryBlockWithAnUnrunnableExitIsInadmissible) {
    const std::string two_exits = R"(job "two-exits"
actor H human levels 1..2
actor R robot
task A "Robot step" by R retries 1 {
  restore {
    task wipe "Wipe the part" by R
    task look "Inspect the part" by H level 2
  }
}
task F "Final" by H after A final
)";
    Job job = parse_ok(two_exits);
    ASSERT_EQ(job.block_exits(0).size(), 2u);
    auto d = verify::check_job(job);
    ASSERT_EQ(codes(d), (std::vector<std::string>{"recovery-inadmissible"}));
    EXPECT_NE(d.items()[0].message.find("A.restore.look needs level 2"), std::string::npos)
        << d.items()[0].message;
    // the other exit unrunnable instead: the same error, for it
    std::string other = two_exits;
    other.replace(other.find("\"Wipe the part\" by R"), 20, "\"Wipe the part\" by H level 2");
    other.replace(other.find("\"Inspect the part\" by H level 2"), 31, "\"Inspect the part\" by R");
    auto e = verify::check_job(parse_ok(other));
    ASSERT_EQ(codes(e), (std::vector<std::string>{"recovery-inadmissible"}));
    EXPECT_NE(e.items()[0].message.find("A.restore.wipe needs level 2"), std::string::npos)
        << e.items()[0].message;
    // both exits runnable at every level: no error
    std::string both = two_exits;
    both.replace(both.find("by H level 2"), 12, "by H");
    EXPECT_TRUE(codes(verify::check_job(parse_ok(both))).empty());
}

TEST(Checks, ARecoveryBlockNeedsOneWayThroughItsChoicesNotEveryTask) {
    const std::string choice = R"(job "or-in-restore"
actor H human levels 1..2
actor R robot
task A "Robot step" by R retries 2 {
  restore {
    task auto "Auto reset" by R
    task hand "Hand reset" by H level 2
    task conf "Confirm reset" by H after auto | hand
  }
}
task F "Final" by H after A final
)";
    Job job = parse_ok(choice);
    auto d = verify::check_job(job);
    // H at level 1: the hand reset cannot run, the auto reset can
    EXPECT_TRUE(codes(d).empty()) << d.items().front().message;
    // the one way left needs a level nobody has with R present
    std::string no_way = choice;
    no_way.replace(no_way.find("by R\n"), 5, "by H level 2\n");
    auto e = verify::check_job(parse_ok(no_way));
    ASSERT_EQ(codes(e), (std::vector<std::string>{"recovery-inadmissible"}));
    EXPECT_NE(e.items()[0].message.find("A.restore.auto needs level 2"), std::string::npos)
        << e.items()[0].message;
    // a correct path whose exit is inadmissible stays an error however its entries choose
    Job chain = parse_ok(R"(job "x"
actor H human levels 1..2
actor R robot
task A "a" by R {
  correct {
    task p "p" by R
    task q "q" by H level 2
    task z "z" by H level 2 after p | q
  }
}
task F "f" by H after A final
)");
    auto c = verify::check_job(chain);
    ASSERT_EQ(codes(c), (std::vector<std::string>{"recovery-inadmissible"}));
    EXPECT_NE(c.items()[0].message.find("A.correct.z needs level 2"), std::string::npos)
        << c.items()[0].message;
}

// recovery-inadmissible names its maximal scenario, and says when it stands for the
// poorer ones too, as infeasible-scenario does
TEST(Checks, AnInadmissibleRecoveryNamesTheClassItStandsFor) {
    auto d = verify::check_job(parse_ok(R"(job "x"
actor H human levels 1..3
actor R robot
task A "a" by R {
  correct {
    task fix "fix" by H level 3
  }
}
task F "f" by H after A final
)"));
    ASSERT_EQ(codes(d), (std::vector<std::string>{"recovery-inadmissible"}));
    EXPECT_NE(d.items()[0].message.find(
                  "scenario H at level 2 (and any with fewer actors or lower levels): the correct "
                  "path of A cannot run where A can: A.correct.fix needs level 3"),
              std::string::npos)
        << d.items()[0].message;
}

// a choice wider than 64 alternatives gets no exclusive sets, so the level rule
// cannot weigh it: check says so; 64 are weighed as usual
TEST(Checks, AChoiceOfMoreThan64AlternativesWarns) {
    auto job_of = [](int n) {
        std::string t = "job \"wide\"\nactor H human levels 1..2\n";
        std::string alternatives;
        for (int i = 1; i <= n; ++i) {
            t += "task A" + std::to_string(i) + " \"a\" by H" + (i == n ? " level 2\n" : "\n");
            alternatives += (i > 1 ? " | A" : "A") + std::to_string(i);
        }
        return t + "task F \"f\" by H after " + alternatives + " final\n";
    };
    auto wide = verify::check_job(parse_ok(job_of(65)));
    ASSERT_EQ(codes(wide), (std::vector<std::string>{"wide-choice"}));
    EXPECT_NE(wide.items()[0].message.find("a choice of 65 alternatives in the precedence of F"),
              std::string::npos)
        << wide.items()[0].message;
    EXPECT_TRUE(codes(verify::check_job(parse_ok(job_of(64)))).empty());
}

TEST(Checks, EveryBundledModelIsClean) {
    for (const char* name :
         {"figure-1", "casing-assembly", "casing-assembly-parallel", "gearbox-assembly"}) {
        Job job = parse_ok(slurp(source_path(std::string("models/") + name + ".job")));
        EXPECT_TRUE(verify::check_job(job).empty()) << name;
    }
}

} // namespace

// Issue 12: check asks Z3 whether a plan exists, a Boolean question, so it
// decides every scenario of the 501-task stations job (the timed encoding left 3
// of 4 undecided) and still names the reasons from the core.
namespace {

TEST(CheckLint, EveryScenarioOfThe501TaskStationsJobIsDecidedByZ3) {
    Job job = parse_ok(stations_job(125));
    ASSERT_EQ(job.top_level_count(), 501u);
    auto verdicts = verify::scenario_verdicts(job);
    ASSERT_EQ(verdicts.size(), 4u);
    for (const auto& v : verdicts) {
        EXPECT_FALSE(v.timed_out) << describe(job, v.scenario);
        EXPECT_TRUE(v.z3) << describe(job, v.scenario);
        EXPECT_TRUE(v.fixpoint) << describe(job, v.scenario);
        // the witness: one way per station, so S0, 125 ways and 125 checks
        EXPECT_EQ(v.witness.size(), 251u) << describe(job, v.scenario);
    }
    auto d = verify::check_job(job);
    EXPECT_TRUE(d.empty()) << (d.empty() ? "" : d.items()[0].message);
}

TEST(CheckLint, TheCoreOfAnInfeasibleStationsJobNamesTheStationsWays) {
    Job job = parse_ok(stations_job(125, 125)); // the last station's novice way needs level 2
    auto verdicts = verify::scenario_verdicts(job);
    ASSERT_EQ(verdicts.size(), 4u);
    for (const auto& v : verdicts) {
        EXPECT_FALSE(v.timed_out);
        EXPECT_EQ(v.z3, v.fixpoint) << describe(job, v.scenario);
    }
    auto d = verify::check_job(job);
    EXPECT_EQ(codes(d), (std::vector<std::string>{"infeasible-scenario"}));
    EXPECT_EQ(d.items()[0].message, "scenario without R, H at level 1: final task S125 cannot be "
                                    "reached: E125 needs level 2; N125 needs "
                                    "level 2; R125 needs R (absent); by the rules S125 comes after "
                                    "R125 | N125 | E125, the final task S125 "
                                    "must be done (Z3's unsat core)");
}

TEST(CheckLint, ALongCoreNamesAFewRulesAndCountsTheRest) {
    Job job = parse_ok(chain_job(10000, true)); // T0 by the optional R, then 10,000 links to F
    auto d = verify::check_job(job);
    EXPECT_EQ(codes(d), (std::vector<std::string>{"infeasible-scenario"}));
    const std::string& m = d.items()[0].message;
    EXPECT_NE(m.find("final task F cannot be reached: T0 needs R (absent); by the rules "),
              std::string::npos)
        << m;
    EXPECT_NE(m.find(" and 9989 more (Z3's unsat core)"), std::string::npos) << m.substr(0, 400);
}

TEST(CheckLint, ATenThousandTaskChainIsCheckedWithoutExhaustingTheStack) {
    std::string text = "job \"chain\"\nactor H human\ntask T0 \"t\" by H\n";
    for (int i = 1; i < 10000; ++i)
        text += "task T" + std::to_string(i) + " \"t\" by H after T" + std::to_string(i - 1) + "\n";
    text += "task F \"f\" by H after T9999 final\n";
    Job job = parse_ok(text);
    EXPECT_TRUE(verify::check_job(job).empty());
    auto verdicts = verify::scenario_verdicts(job);
    ASSERT_EQ(verdicts.size(), 1u);
    EXPECT_FALSE(verdicts[0].timed_out);
    EXPECT_TRUE(verdicts[0].z3);
    ASSERT_EQ(verdicts[0].witness.size(), 10001u); // every task, one after another
    EXPECT_DOUBLE_EQ(verdicts[0].makespan, 10001);
}

TEST(CheckLint, AThousandWayAndOnOneHumanIsOnePlanOfEveryTask) {
    std::string text = "job \"wide\"\nactor H human\n", after;
    for (int i = 1; i <= 1000; ++i) {
        text += "task T" + std::to_string(i) + " \"t\" by H duration 0.5\n";
        after += (i > 1 ? " & T" : "T") + std::to_string(i);
    }
    Job job = parse_ok(text + "task F \"f\" by H after " + after + " final\n");
    auto verdicts = verify::scenario_verdicts(job);
    ASSERT_EQ(verdicts.size(), 1u);
    EXPECT_TRUE(verdicts[0].z3);
    // the list schedule: one human, so one task after another
    EXPECT_DOUBLE_EQ(verdicts[0].makespan, 501);
    EXPECT_TRUE(verify::check_job(job).empty());
}

} // namespace

namespace {

// Relevance's encoding reads "φ without u" through prefix and suffix terms: a
// wide `|` whose operands each add a needless task (each irrelevant), and a task
// named twice under one node.
TEST(CheckLint, EveryNeedlessTaskOfAWideChoiceIsIrrelevant) {
    std::string text = "job \"wide\"\nactor H human\ntask A \"a\" by H\ntask B \"b\" by H\n",
                after = "A";
    for (int i = 1; i <= 300; ++i) {
        text += "task T" + std::to_string(i) + " \"t\" by H\n";
        after += " | (A & T" + std::to_string(i) + ")";
    }
    Job job = parse_ok(text + "task F \"f\" by H after (" + after + ") & (B | (A & B)) final\n");
    auto irrelevant = verify::irrelevant_tasks(job);
    ASSERT_EQ(irrelevant.size(), 300u);
    EXPECT_EQ(job.id(irrelevant.front()), "T1");
    EXPECT_EQ(job.id(irrelevant.back()), "T300");
}

} // namespace
