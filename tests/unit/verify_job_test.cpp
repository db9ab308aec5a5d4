// verify::verify_job, the library call behind `hrcplan verify`: a bundled model
// holds, a seeded bug is violated with a counterexample that the core replays to
// the violation, a bound gives incomplete (never holds), and verify --json writes
// the counterexample's events as the objects `hrcplan run` reads.
#include "test_util.hpp"

#include "cli/driver.hpp"
#include "cli_run.hpp"

#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/distributed.hpp>
#include <hrcplan/verify/verify_job.hpp>

#include <nlohmann/json.hpp>

#include <atomic>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

verify::VerifyOptions explorer_only() {
    verify::VerifyOptions o;
    o.spin = false;
    o.threads = 2;
    return o;
}

const char* const seeded_bug = "models/broken-runtime/failure-then-loss.job";

TEST(VerifyJob, ABundledModelHoldsInEveryScenario) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    auto r = verify::verify_job(job, explorer_only());
    EXPECT_EQ(r.verdict, verify::Verdict::holds) << r.why;
    EXPECT_TRUE(r.ok);
    EXPECT_TRUE(r.holds && r.complete && r.engines_agree);
    ASSERT_EQ(r.scenarios.size(), scenario_space(job).size());
    std::size_t states = 0;
    for (const auto& row : r.scenarios) {
        ASSERT_EQ(row.engines.size(), 1u);
        const auto& e = row.engines[0];
        EXPECT_EQ(e.engine, verify::Engine::explore);
        EXPECT_EQ(e.verdict(), verify::Verdict::holds);
        EXPECT_GT(e.states, 10u);
        EXPECT_GE(e.transitions, e.states - 1);
        EXPECT_GT(e.bytes_per_state(), 0.0);
        EXPECT_FALSE(e.counterexample);
        states += e.states;
    }
    EXPECT_EQ(r.explored, states);
    EXPECT_GT(states, 400u); // 496 with the dead-task reduction, 656 without
    EXPECT_TRUE(r.counterexamples().empty());
    EXPECT_FALSE(r.spin);
    // T1 has no recovery and no alternative: a single point of failure, a finding
    bool t1 = false;
    for (const auto& p : r.single_points)
        t1 = t1 || job.id(p.task) == "T1";
    EXPECT_TRUE(t1);
    EXPECT_TRUE(r.has_findings());
    EXPECT_GT(r.findings.warning_count(), 0u);
    EXPECT_EQ(r.findings.error_count(), 0u);
    // ... which --strict makes errors, and the report not ok (the verdict still holds)
    auto strict = explorer_only();
    strict.strict = true;
    strict.scenarios = {full_scenario(job)};
    auto s = verify::verify_job(job, strict);
    EXPECT_EQ(s.verdict, verify::Verdict::holds);
    EXPECT_FALSE(s.ok);
    EXPECT_GT(s.findings.error_count(), 0u);
}

TEST(VerifyJob, ASeededBugIsViolatedAndItsCounterexampleReplaysToTheViolation) {
    Job job = parse_ok(slurp(source_path(seeded_bug)));
    auto r = verify::verify_job(job, explorer_only());
    EXPECT_EQ(r.verdict, verify::Verdict::violated);
    EXPECT_FALSE(r.ok);
    EXPECT_FALSE(r.holds);
    auto found = r.counterexamples();
    ASSERT_FALSE(found.empty());
    for (const auto& [engine, c] : found) {
        EXPECT_EQ(engine, "explore");
        EXPECT_EQ(c->property, verify::Property::resilience) << c->message;
        // event by event through the core, from the counterexample's own scenario
        auto started = start(job, c->scenario);
        ASSERT_TRUE(started.ok());
        State st = schedule(started.value()).state;
        for (const Event& ev : c->events) {
            EXPECT_FALSE(finished(st)) << describe(ev);
            auto next = observe(st, ev);
            ASSERT_TRUE(next.ok()) << describe(ev) << ": " << next.error().message;
            st = schedule(next.value()).state;
        }
        // I7 broken: the run ends within the bound without the final task
        EXPECT_FALSE(finished(st));
        EXPECT_TRUE(blocked(st).has_value());
        EXPECT_LE(c->events.size(), 3u); // breadth first: T1 succeeds, T2 fails, R is lost
    }
    // the counterexample is an error at the task of its last failure (T2)
    ASSERT_GT(r.findings.error_count(), 0u);
    EXPECT_EQ(r.findings.items().front().code, "counterexample");
    EXPECT_EQ(r.findings.items().front().pos.line, job.pos(*job.find("T2")).line);
    // one failure alone is handled
    auto one = explorer_only();
    one.max_failures = 1;
    EXPECT_EQ(verify::verify_job(job, one).verdict, verify::Verdict::holds);
}

TEST(VerifyJob, ABoundGivesIncompleteNeverHolds) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    auto few = explorer_only();
    few.max_states = 50;
    auto r = verify::verify_job(job, few);
    EXPECT_EQ(r.verdict, verify::Verdict::incomplete);
    EXPECT_FALSE(r.ok);
    EXPECT_FALSE(r.complete);
    EXPECT_NE(r.why.find("state bound"), std::string::npos) << r.why;
    // the full scenario's search is stopped; a small scenario may finish within the bound
    ASSERT_FALSE(r.scenarios.empty());
    EXPECT_EQ(r.scenarios.front().engines.at(0).verdict(), verify::Verdict::incomplete);
    for (const auto& row : r.scenarios) {
        const auto& e = row.engines.at(0);
        EXPECT_TRUE(e.verdict() == verify::Verdict::incomplete || e.states <= few.max_states);
    }
    auto tiny = explorer_only();
    tiny.max_memory = 1024;
    tiny.failure_sets = false;
    auto m = verify::verify_job(job, tiny);
    EXPECT_EQ(m.verdict, verify::Verdict::incomplete);
    EXPECT_NE(m.why.find("memory"), std::string::npos) << m.why;
    EXPECT_FALSE(m.ok);
    // a scenario space too large to enumerate verifies nothing, and says so
    auto none = explorer_only();
    none.max_scenarios = 1;
    auto n = verify::verify_job(job, none);
    EXPECT_EQ(n.verdict, verify::Verdict::incomplete);
    EXPECT_TRUE(n.scenarios.empty());
    EXPECT_FALSE(n.ok);
}

TEST(VerifyJob, OneProcessGroupGivesTheSameSearch) {
    Job job = parse_ok(slurp(source_path(seeded_bug)));
    auto plain = explorer_only();
    plain.failure_sets = false;
    auto group = verify::single_exchange();
    auto spread = plain;
    spread.group = group.get();
    auto a = verify::verify_job(job, plain), b = verify::verify_job(job, spread);
    EXPECT_EQ(b.verdict, verify::Verdict::violated);
    ASSERT_EQ(a.scenarios.size(), b.scenarios.size());
    for (std::size_t i = 0; i < a.scenarios.size(); ++i) {
        EXPECT_EQ(a.scenarios[i].engines.at(0).states, b.scenarios[i].engines.at(0).states);
        EXPECT_EQ(b.scenarios[i].engines.at(0).processes, 1);
    }
}

TEST(VerifyJob, FailureSetsAndProgress) {
    Job job = parse_ok(slurp(source_path("models/regressions/mandatory-in-choice.job")));
    auto o = explorer_only();
    std::atomic<std::size_t> done{0};
    o.progress = [&](const verify::VerifyProgress& p) {
        if (p.done)
            ++done;
    };
    auto r = verify::verify_job(job, o);
    EXPECT_EQ(r.verdict, verify::Verdict::holds);
    EXPECT_EQ(done.load(), r.scenarios.size());
    ASSERT_EQ(r.failure_sets.size(), r.scenarios.size());
    bool b = false;
    for (const auto& f : r.failure_sets)
        for (const auto& set : f.sets)
            b = b || (set.atoms.size() == 1 && describe(job, set.atoms[0]) == "B fails");
    EXPECT_TRUE(b);
    EXPECT_TRUE(r.failure_sets_complete);
}

// --strict asks that no failure set blocks the job. A search for the sets that a bound
// stopped has not shown that, even when it found none: the report is not ok and says why.
TEST(VerifyJob, StrictNeedsTheWholeSearchForFailureSets) {
    // every task is restored or corrected: one failure never blocks
    Job job = parse_ok(R"(job "all recovered"
actor H human
actor R robot
task A "a" by R { restore { task ha "home a" by H } correct { task ca "a by hand" by H } }
task B "b" by R after A { restore { task hb "home b" by H } correct { task cb "b by hand" by H } }
task F "f" by H after B final { restore { task hf "home f" by R } correct { task cf "by R" by R } }
)");
    auto o = explorer_only();
    o.max_failures = 1;
    o.strict = true;
    auto whole = verify::verify_job(job, o);
    ASSERT_EQ(whole.verdict, verify::Verdict::holds) << whole.why;
    ASSERT_TRUE(whole.failure_sets_complete);
    ASSERT_FALSE(whole.has_findings());
    EXPECT_TRUE(whole.ok); // complete, and no set: --strict is satisfied
    std::size_t explored = 0, searched = 0;
    for (const auto& row : whole.scenarios)
        explored = std::max(explored, row.engines.at(0).states);
    for (const auto& f : whole.failure_sets)
        searched = std::max(searched, f.states);
    // a bound that the explorer's searches stay under and the failure sets' do not
    ASSERT_LT(explored, searched) << explored << " " << searched;
    o.max_states = explored;
    auto cut = verify::verify_job(job, o);
    EXPECT_TRUE(cut.complete); // the properties' searches finished ...
    EXPECT_EQ(cut.verdict, verify::Verdict::holds);
    EXPECT_FALSE(cut.failure_sets_complete); // ... the failure sets' did not
    EXPECT_FALSE(cut.has_findings());
    EXPECT_FALSE(cut.ok);
    EXPECT_NE(cut.why.find("failure sets was incomplete"), std::string::npos) << cut.why;
    o.strict = false; // without --strict the sets are findings only: the verdict stands
    EXPECT_TRUE(verify::verify_job(job, o).ok);
}

TEST(VerifyJob, JsonCounterexamplesAreTheEventsRunReads) {
    std::string file = source_path(seeded_bug);
    auto run = cli_run({"verify", file, "--engine", "explore", "--json", "--no-progress"});
    ASSERT_EQ(run.code, 1) << run.err;
    auto j = nlohmann::json::parse(run.out);
    EXPECT_EQ(j["result"], "violated");
    EXPECT_EQ(j["verdict"], "failed");
    auto r = verify::verify_job(parse_ok(slurp(file)), explorer_only());
    ASSERT_EQ(j["scenarios"].size(), r.scenarios.size());
    std::size_t checked = 0;
    for (std::size_t i = 0; i < r.scenarios.size(); ++i) {
        const auto& e = r.scenarios[i].engines.at(0);
        const auto& je = j["scenarios"][i]["engines"]["explore"];
        if (!e.counterexample) {
            EXPECT_FALSE(je.contains("counterexample"));
            continue;
        }
        const auto& events = je["counterexample"]["events"];
        ASSERT_EQ(events.size(), e.counterexample->events.size());
        for (std::size_t k = 0; k < events.size(); ++k) {
            ASSERT_TRUE(events[k].is_object()) << events[k];
            auto ev = cli::parse_event(events[k]);
            ASSERT_TRUE(ev.ok()) << events[k];
            EXPECT_EQ(describe(ev.value()), describe(e.counterexample->events[k]));
            ++checked;
        }
    }
    EXPECT_GT(checked, 0u);
    EXPECT_NE(run.out.find(R"("event": "actor_lost")"), std::string::npos) << run.out;
    EXPECT_NE(run.out.find(R"("kind": "non_restorable")"), std::string::npos) << run.out;
}

} // namespace
