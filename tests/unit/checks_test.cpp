#include "test_util.hpp"

#include <hrcplan/verify/checks.hpp>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

Scenario scenario(const Job& job, std::vector<std::string> absent, std::vector<std::pair<std::string, int>> levels) {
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
    EXPECT_EQ(classes[0].why, (std::vector<std::string>{"T2 needs R (absent)", "T4 needs Bob (absent)"}));
    EXPECT_TRUE(classes[0].has_lower);
    EXPECT_EQ(describe(job, classes[1].scenario), "without Bob, Ann at level 1");
    EXPECT_EQ(classes[1].why, (std::vector<std::string>{"T3 needs level 2", "T4 needs Bob (absent)"}));
    // every scenario below a class is infeasible, every other one feasible
    for (const auto& s : scenario_space(job)) {
        bool in_class = false;
        for (const auto& c : classes)
            in_class = in_class || dominated_by(job, s, c.scenario);
        EXPECT_EQ(verify::feasible(job, s), !in_class) << describe(job, s);
    }
}

TEST(Feasibility, TheIssuesExampleWording) {
    Job job = parse_ok("job \"x\"\nactor H human levels 1..3\nactor R robot optional\n"
                       "task B \"b\" by R\ntask C \"c\" by H level 3\ntask F \"f\" by H after B | C final\n");
    auto d = verify::check_job(job);
    ASSERT_EQ(d.error_count(), 1u);
    EXPECT_EQ(d.items()[0].message, "scenario without R, H at level 2 (and any with fewer actors or lower levels): "
                                    "final task F cannot be reached: B needs R (absent); C needs level 3; by the rules F comes after B | C, "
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

TEST(Checks, EveryBundledModelIsClean) {
    for (const char* name : {"figure-1", "casing-assembly", "casing-assembly-parallel", "gearbox-assembly"}) {
        Job job = parse_ok(slurp(source_path(std::string("models/") + name + ".job")));
        EXPECT_TRUE(verify::check_job(job).empty()) << name;
    }
}

} // namespace
