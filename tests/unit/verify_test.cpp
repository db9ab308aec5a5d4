// hrcplan verify and the explorer: the good models verify clean, every seeded bug
// in models/broken-runtime/ fails with a counterexample the core replays, and the
// models of impossible bug classes verify clean.
#include "test_util.hpp"

#include "cli/commands.hpp"
#include "cli_run.hpp"

#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/explore.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

TEST(Verify, EveryGoodModelVerifiesClean) {
    for (const auto& dir : {"models", "models/impossible", "models/regressions"})
        for (const auto& file : jobs_in(dir)) {
            auto r = cli_run({"verify", file, "--engine", "explore"});
            EXPECT_EQ(r.code, 0) << file << "\n" << r.out << r.err;
            EXPECT_NE(r.out.find("verdict: all properties hold in every scenario"),
                      std::string::npos)
                << file;
        }
}

TEST(Verify, EverySeededBugFailsWithACounterexampleTheCoreReplays) {
    auto files = jobs_in("models/broken-runtime");
    ASSERT_GE(files.size(), 4u);
    for (const auto& file : files) {
        auto r = cli_run({"verify", file, "--engine", "explore"});
        EXPECT_EQ(r.code, 1) << file << "\n" << r.out;
        EXPECT_NE(r.out.find("explore counterexample"), std::string::npos) << file;
        EXPECT_NE(r.out.find("replayed in the core:"), std::string::npos) << file;
        // and through the API: the events fit the core, and the run ends blocked
        Job job = parse_ok(slurp(file));
        bool found = false;
        for (const Scenario& s : scenario_space(job)) {
            auto x = verify::explore(job, s);
            if (!x.violation)
                continue;
            found = true;
            auto rep = verify::replay_events(job, s, x.violation->events, 2);
            EXPECT_TRUE(rep.fits) << file;
            EXPECT_FALSE(rep.finished) << file;
            EXPECT_TRUE(rep.blocked.has_value()) << file;
            EXPECT_EQ(x.violation->property, verify::Property::resilience)
                << file << ": " << x.violation->message;
        }
        EXPECT_TRUE(found) << file;
    }
}

TEST(Verify, TheStaticallyInvisibleBugPassesCheckButNotVerify) {
    std::string file = source_path("models/broken-runtime/failure-then-loss.job");
    EXPECT_EQ(cli_run({"check", "--werror", file}).code, 0);
    auto r = cli_run({"verify", file, "--engine", "explore"});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.out.find("failed(T2, non_restorable)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("actor_lost(R)"), std::string::npos) << r.out;
}

TEST(Verify, BoundsAndOptionsChangeWhatIsExplored) {
    Job job = parse_ok(slurp(source_path("models/broken-runtime/failure-then-loss.job")));
    Scenario s = full_scenario(job);
    verify::ExploreOptions o;
    o.max_failures = 1; // one failure or loss alone is handled
    EXPECT_FALSE(verify::explore(job, s, o).violation);
    o.max_failures = 2;
    o.actor_loss = false; // without losses too
    EXPECT_FALSE(verify::explore(job, s, o).violation);
    o.actor_loss = true;
    auto r = verify::explore(job, s, o);
    ASSERT_TRUE(r.violation);
    // BFS: the shortest run that breaks it
    EXPECT_EQ(r.violation->events.size(), 3u); // T1 succeeds, T2 fails, R is lost
    // K = 0: only the nominal runs (one order of completions per running set)
    o.max_failures = 0;
    auto nominal = verify::explore(job, s, o);
    EXPECT_FALSE(nominal.violation);
    EXPECT_GT(nominal.finished, 0u);
    EXPECT_LT(nominal.states, r.states);
    // the CLI takes the same bounds
    EXPECT_EQ(cli_run({"verify", source_path("models/broken-runtime/failure-then-loss.job"),
                       "--max-failures", "1", "--engine", "explore"})
                  .code,
              0);
    EXPECT_EQ(cli_run({"verify", source_path("models/broken-runtime/failure-then-loss.job"),
                       "--no-actor-loss", "--engine", "explore"})
                  .code,
              0);
}

TEST(Verify, StateCountsAreDeterministicAndDistinctStatesAreKeyedApart) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    Scenario s = full_scenario(job);
    auto a = verify::explore(job, s), b = verify::explore(job, s);
    EXPECT_EQ(a.states, b.states);
    EXPECT_EQ(a.transitions, b.transitions);
    EXPECT_GT(a.states, 100u);
    EXPECT_TRUE(a.complete);
    auto st = start(job, s).value();
    auto sch = schedule(st);
    EXPECT_NE(verify::state_key(st), verify::state_key(sch.state));
    EXPECT_EQ(verify::state_key(sch.state), verify::state_key(schedule(st).state));
}

TEST(Verify, JsonStrictAndSinglePointsOfFailure) {
    std::string file = source_path("models/casing-assembly.job");
    auto r = cli_run({"verify", file, "--json", "--engine", "explore"});
    ASSERT_EQ(r.code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["verdict"], "ok");
    EXPECT_EQ(j["result"], "holds");
    EXPECT_EQ(j["why"], "");
    EXPECT_EQ(j["scenarios"].size(), 4u);
    EXPECT_TRUE(j["scenarios"][0]["engines"]["explore"]["holds"].get<bool>());
    EXPECT_GT(j["scenarios"][0]["engines"]["explore"]["states"].get<int>(), 100);
    // T1 has no recovery and no alternative: its failure alone blocks the job
    bool t1 = false;
    for (const auto& p : j["single_points_of_failure"])
        t1 = t1 || p["task"] == "T1";
    EXPECT_TRUE(t1);
    EXPECT_EQ(cli_run({"verify", file, "--strict", "--engine", "explore"}).code, 1);
    // one scenario only
    auto one = nlohmann::json::parse(
        cli_run({"verify", file, "--level", "1", "--without", "R", "--json", "--engine", "explore"})
            .out);
    EXPECT_EQ(one["scenarios"].size(), 1u);
    EXPECT_EQ(one["scenarios"][0]["scenario"], "without R, H at level 1");
}

TEST(Verify, LosingABusyActorRetriesItsTaskEvenWithoutRetriesLeft) {
    // the task did not fail, its actor left: another actor takes it
    Job job = parse_ok("job \"j\"\nactor A human optional\nactor B human\n"
                       "task T1 \"t\" by any human\ntask T2 \"f\" by B after T1 final\n");
    auto st = schedule(start(job, full_scenario(job)).value()).state;
    ASSERT_EQ(st.status(0), Status::running);
    ASSERT_EQ(st.run(0).actor, 0u); // A took it
    auto lost = observe(st, ActorLost{"A"});
    ASSERT_TRUE(lost.ok());
    EXPECT_EQ(lost.value().status(0), Status::pending);
    auto again = schedule(lost.value());
    ASSERT_EQ(again.assignments.size(), 1u);
    EXPECT_EQ(again.assignments[0].actor, 1u); // B
}

} // namespace
