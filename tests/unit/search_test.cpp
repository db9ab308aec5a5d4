// The explorer at scale (issue 12): packed states, hash compaction, symmetry
// between interchangeable actors, worker threads, the memory and state bounds,
// and what verify reports of them.
#include "../../verify/search.hpp"
#include "cli_run.hpp"
#include "lines.hpp"
#include "test_util.hpp"

#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/distributed.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/failure_sets.hpp>
#include <hrcplan/verify/spin.hpp>
#include <hrcplan/verify/verify_job.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <barrier>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

namespace {

using namespace hrcplan;
using namespace hrcplan::testing;

// dead_tasks off unless asked: each test looks at one reduction
verify::ExploreOptions with(bool symmetry, bool compact = false, unsigned threads = 1,
                            bool dead_tasks = false) {
    verify::ExploreOptions o;
    o.symmetry = symmetry;
    o.dead_tasks = dead_tasks;
    o.compact = compact;
    o.threads = threads;
    return o;
}

std::string write_temp(const std::string& name, const std::string& text) {
    auto path = std::filesystem::temp_directory_path() / ("hrcplan-search-" + name);
    std::ofstream(path) << text;
    return path.string();
}

TEST(Search, PackedStatesTakeAtMost64BytesEach) {
    Job job = parse_ok(lines_job(2, 2));
    auto r = verify::explore(job, full_scenario(job), with(false));
    ASSERT_TRUE(r.complete);
    ASSERT_FALSE(r.violation);
    ASSERT_GT(r.states, 1000u);
    EXPECT_LE(static_cast<double>(r.stored_bytes) / static_cast<double>(r.states), 64.0);
}

TEST(Search, HashCompactionFindsTheSameStatesAndSaysHowLikelyAMissIs) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    for (const auto& s : scenario_space(job)) {
        auto exact = verify::explore(job, s, with(false));
        auto compact = verify::explore(job, s, with(false, true));
        EXPECT_EQ(exact.states, compact.states);
        EXPECT_EQ(exact.violation.has_value(), compact.violation.has_value());
        EXPECT_TRUE(compact.compact);
        EXPECT_EQ(exact.omission_probability, 0.0);
        EXPECT_GT(compact.omission_probability, 0.0);
        EXPECT_LT(compact.omission_probability, 1e-9);
        // fingerprints and no trace: less than the packed keys and their trace
        EXPECT_LT(compact.stored_bytes, exact.stored_bytes);
    }
}

// The compact set on a million keys: each is new once and seen after, and the
// buckets split as they fill, so that a state takes under 8 bytes (one shard, and
// the 64 shards of several threads)
TEST(Search, AFingerprintTakesUnderEightBytesOnceTheBucketsHaveSplit) {
    for (unsigned threads : {1u, 2u}) {
        verify::search::Visited v(true, threads);
        constexpr std::uint32_t n = 1'000'000;
        std::size_t fresh = 0;
        for (std::uint32_t i = 0; i < n; ++i) {
            const std::uint32_t key[2] = {i, i * 2654435761u};
            fresh += v.insert(key);
        }
        EXPECT_EQ(fresh, n);
        EXPECT_EQ(v.size(), n);
        std::size_t again = 0;
        for (std::uint32_t i = 0; i < n; i += 7) {
            const std::uint32_t key[2] = {i, i * 2654435761u};
            again += v.insert(key);
        }
        EXPECT_EQ(again, 0u); // every one found, in whichever bucket it went after splits
        EXPECT_EQ(v.size(), n);
        const std::uint32_t other[3] = {1, 2, 3};
        EXPECT_TRUE(v.insert(other));
        EXPECT_LT(static_cast<double>(v.bytes()) / n, 8.0) << threads;
        EXPECT_GT(static_cast<double>(v.bytes()) / n, 5.0) << threads; // 6 or 7 stored
    }
}

TEST(Search, ACompactSearchStillGivesTheShortestCounterexample) {
    Job job = parse_ok(slurp(source_path("models/broken-runtime/failure-then-loss.job")));
    bool found = false;
    for (const auto& s : scenario_space(job)) {
        auto exact = verify::explore(job, s, with(true, false, 1, true));
        auto compact = verify::explore(job, s, with(true, true, 1, true));
        ASSERT_EQ(exact.violation.has_value(), compact.violation.has_value());
        if (!exact.violation)
            continue;
        found = true;
        EXPECT_EQ(compact.violation->property, exact.violation->property);
        EXPECT_EQ(compact.violation->events.size(), exact.violation->events.size());
        EXPECT_GT(compact.violation->events.size(), 0u);
        EXPECT_EQ(compact.violation->message, exact.violation->message);
    }
    EXPECT_TRUE(found);
}

TEST(Search, DeadTasksMergeRunsThatDifferOnlyInFinishedWork) {
    // which way a finished station took, and how often its robot failed, is read
    // by nothing any more: with the reduction those runs are one state
    Job job = parse_ok(lines_job(2, 3));
    for (const auto& s : scenario_space(job)) {
        auto full = verify::explore(job, s, with(false));
        auto dead = verify::explore(job, s, with(false, false, 1, true));
        ASSERT_TRUE(full.complete && dead.complete);
        EXPECT_EQ(dead.violation.has_value(), full.violation.has_value()) << describe(job, s);
        EXPECT_EQ(dead.finished > 0, full.finished > 0);
        EXPECT_LE(dead.max_depth, full.max_depth); // a class is as near as its nearest member
        EXPECT_TRUE(dead.dead_tasks);
        EXPECT_FALSE(full.dead_tasks);
        EXPECT_LT(dead.states * 2, full.states) << describe(job, s); // at least halved here
    }
}

TEST(Search, ATaskReadOnlyByAFailedOneIsDeadToo) {
    // found by Reductions.DeadTasksAreAQuotient: T1 corrected (failed) or T2 restored
    // (done) leave T0 read by nothing; when only a done reader counted, the two runs
    // got different keys one move later, and the reduced search lost states
    Job job = parse_ok("job \"sym\"\nactor H1 human\nactor R1 robot\nactor R2 robot\n"
                       "task T0 \"t\" by any robot uses fixture\n"
                       "task T1 \"t\" by any robot after T0 uses fixture {\n"
                       "  correct {\n    task hand \"h\" by any human duration 2\n  }\n}\n"
                       "task T2 \"t\" by any robot after T1 uses fixture retries 1 {\n"
                       "  restore {\n    task back \"b\" by any robot\n  }\n}\n"
                       "task T3 \"t\" by any robot after T0 uses fixture\n"
                       "task T4 \"t\" by any robot after T2 & T0 uses fixture\n"
                       "task F \"f\" by any human after T3 & T4 final\n");
    const Scenario s = full_scenario(job);
    verify::search::Packer reduced(job, false, false, true);
    auto collect = [&](std::set<std::vector<std::uint32_t>>& keys) {
        return [&](const State& st) {
            std::vector<std::uint32_t> key;
            reduced.pack(st, key);
            keys.insert(std::move(key));
        };
    };
    std::set<std::vector<std::uint32_t>> of_full, of_dead;
    auto o = with(false);
    o.visit = collect(of_full);
    auto full = verify::explore(job, s, o);
    auto od = with(false, false, 1, true);
    od.visit = collect(of_dead);
    auto dead = verify::explore(job, s, od);
    ASSERT_FALSE(full.violation);
    ASSERT_FALSE(dead.violation);
    EXPECT_LT(dead.states, full.states);
    EXPECT_EQ(dead.states, of_dead.size());
    EXPECT_EQ(of_full, of_dead); // every class of the full search, and no other
}

// A done or failed task keeps only its status in a reduced key: two runs that
// differ only in how often T0 and T1 failed before T1 was corrected are one state.
TEST(Search, ADoneOrFailedTaskKeepsOnlyItsStatus) {
    Job job = parse_ok("job \"dead\"\nactor H human\nactor R robot\n"
                       "task T0 \"t\" by R retries 1\n"
                       "task T1 \"t\" by R after T0 retries 1 {\n"
                       "  correct {\n    task fix \"f\" by H\n  }\n}\n"
                       "task F \"f\" by H after T1 final\n");
    auto run = [&](const std::vector<Event>& events) {
        State s = schedule(start(job, full_scenario(job)).value()).state;
        for (const Event& e : events) {
            auto next = observe(s, e);
            EXPECT_TRUE(next.ok()) << (next.ok() ? "" : next.error().message);
            s = schedule(next.value()).state;
        }
        return s;
    };
    const FailureKind again = FailureKind::restorable, fix = FailureKind::non_restorable;
    State x = run({Failed{"T0", again}, Succeeded{"T0"}, Failed{"T1", fix}});
    State y = run({Succeeded{"T0"}, Failed{"T1", again}, Failed{"T1", fix}});
    ASSERT_EQ(x.status(*job.find("T1")), Status::failed);
    ASSERT_EQ(y.status(*job.find("T1")), Status::failed);
    ASSERT_NE(x.run(*job.find("T0")).failures, y.run(*job.find("T0")).failures);
    auto key = [&](const State& s, bool dead) {
        verify::search::Packer p(job, false, false, dead);
        std::vector<std::uint32_t> k;
        p.pack(s, k);
        return k;
    };
    EXPECT_NE(key(x, false), key(y, false)); // the abstraction's own keys tell them apart
    EXPECT_EQ(key(x, true), key(y, true));   // T0 and T1 are read by nothing: one state
}

// Issue 32: the docs' claim about the dead-task rule, held by a test the mutation
// campaign runs. A task read only by failed (corrected) tasks is dead too: the
// casing model's scenarios store 496 states with the rule, 537 with the "only done
// readers" version (mutant dead-tasks-only-done-readers in tools/mutants.txt,
// which names this test), which is still a quotient, only a coarser one.
TEST(Search, TheDeadTaskRuleCountsFailedReadersAsDone) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    std::size_t states = 0;
    for (const Scenario& s : scenario_space(job)) {
        auto r = verify::explore(job, s, with(false, false, 1, true));
        ASSERT_TRUE(r.complete);
        ASSERT_FALSE(r.violation);
        states += r.states;
    }
    EXPECT_EQ(states, 496u);
}

// Issue 32: a live task's own counters are part of its key. A failing twice and B
// once, or A once and B twice: the same statuses, the same budget, both tasks with
// counters; only how many retries each has left tells the two apart (with the
// counts left out, mutant packed-key-drops-counters, the two became one state).
TEST(Search, ALiveTasksFailureCountIsPartOfItsKey) {
    Job job = parse_ok("job \"two\"\nactor H human\nactor R robot\n"
                       "task A \"a\" by R retries 2\ntask B \"b\" by H retries 2\n"
                       "task F \"f\" by H after A & B final\n");
    auto run = [&](const std::vector<const char*>& failing) {
        State s = schedule(start(job, full_scenario(job)).value()).state;
        for (const char* t : failing)
            s = schedule(observe(s, Failed{t, FailureKind::restorable}).value()).state;
        return s;
    };
    State a = run({"A", "A", "B"});
    State b = run({"A", "B", "B"});
    ASSERT_EQ(a.status(*job.find("A")), Status::running);
    ASSERT_EQ(b.status(*job.find("B")), Status::running);
    ASSERT_EQ(a.failures(), b.failures());
    for (bool dead : {false, true}) {
        verify::search::Packer p(job, false, false, dead);
        std::vector<std::uint32_t> ka, kb;
        p.pack(a, ka);
        p.pack(b, kb);
        EXPECT_NE(ka, kb) << "dead-task reduction " << dead;
    }
}

// Issue 32: symmetry classes are actors of one kind, one optionality and one
// level range that no task names (mutant symmetry-ignores-levels merged humans of
// different ranges, whose runs differ by the level rule).
TEST(Search, ActorsOfDifferentLevelRangesAreNotInterchangeable) {
    auto classes = [](const char* actors) {
        Job job = parse_ok(std::string("job \"c\"\n") + actors +
                           "task A \"a\" by any human\ntask F \"f\" by any human after A final\n");
        return verify::search::interchangeable_actors(job);
    };
    EXPECT_EQ(classes("actor H1 human levels 1..2\nactor H2 human levels 1..2\n").size(), 1u);
    EXPECT_TRUE(classes("actor H1 human levels 1..2\nactor H2 human levels 1..1\n").empty());
    EXPECT_TRUE(classes("actor H1 human levels 2..2\nactor H2 human levels 1..2\n").empty());
    EXPECT_TRUE(classes("actor H1 human\nactor H2 human optional\n").empty());
}

TEST(Search, SeededBugsAreFoundAsShortWithEveryReduction) {
    for (const auto& file : jobs_in("models/broken-runtime")) {
        Job job = parse_ok(slurp(file));
        bool found = false;
        for (const auto& s : scenario_space(job)) {
            auto none = verify::explore(job, s, with(false));
            for (const auto& o :
                 {with(true), with(false, false, 1, true), with(true, true, 2, true)}) {
                auto r = verify::explore(job, s, o);
                ASSERT_EQ(r.violation.has_value(), none.violation.has_value()) << file;
                if (!none.violation)
                    continue;
                found = true;
                EXPECT_EQ(r.violation->property, none.violation->property) << file;
                EXPECT_EQ(r.violation->events.size(), none.violation->events.size()) << file;
                auto rep = verify::replay_events(job, s, r.violation->events, 2);
                EXPECT_TRUE(rep.fits) << file;
                EXPECT_FALSE(rep.finished) << file;
            }
        }
        EXPECT_TRUE(found) << file;
    }
}

TEST(Search, InterchangeableRobotsAreMergedBySymmetry) {
    Job job = parse_ok(lines_job(2, 2, true));
    const Scenario s = full_scenario(job);
    auto reduced = verify::explore(job, s, with(true));
    auto full = verify::explore(job, s, with(false));
    EXPECT_EQ(reduced.symmetry_classes, 1u); // R1 and R2; the humans differ (H2 is optional)
    EXPECT_EQ(full.symmetry_classes, 0u);
    ASSERT_TRUE(reduced.complete && full.complete);
    EXPECT_FALSE(reduced.violation);
    EXPECT_FALSE(full.violation);
    EXPECT_LT(reduced.states, full.states);
    EXPECT_GT(reduced.finished, 0u);
}

TEST(Search, NamedActorsAreNotInterchangeable) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    EXPECT_EQ(verify::explore(job, full_scenario(job), with(true)).symmetry_classes, 0u);
    Job two = parse_ok(
        "job \"j\"\nactor H human\nactor R1 robot\nactor R2 robot\n"
        "task A \"a\" by any robot\ntask B \"b\" by R1 after A\ntask C \"c\" by H after B final\n");
    EXPECT_EQ(verify::explore(two, full_scenario(two), with(true)).symmetry_classes, 0u);
}

TEST(Search, SymmetryKeepsACounterexampleAndItReplays) {
    // two interchangeable robots; a loss of either blocks the job: I7 fails either way
    Job job =
        parse_ok("job \"j\"\nactor H human\nactor R1 robot optional\nactor R2 robot optional\n"
                 "task A \"a\" by any robot duration 2\ntask B \"b\" by any robot duration 2\n"
                 "task C \"c\" by H after A & B final\n");
    const Scenario s = full_scenario(job);
    auto reduced = verify::explore(job, s, with(true));
    auto full = verify::explore(job, s, with(false));
    EXPECT_EQ(reduced.symmetry_classes, 1u);
    ASSERT_TRUE(full.violation);
    ASSERT_TRUE(reduced.violation);
    EXPECT_EQ(reduced.violation->property, full.violation->property);
    EXPECT_EQ(reduced.violation->events.size(), full.violation->events.size()); // both shortest
    auto rep = verify::replay_events(job, s, reduced.violation->events, 2);
    EXPECT_TRUE(rep.fits);
    EXPECT_FALSE(rep.finished);
}

TEST(Search, ThreadsFindTheSameStatesAndAShortestCounterexample) {
    Job job = parse_ok(lines_job(2, 2));
    for (const auto& s : scenario_space(job)) {
        auto one = verify::explore(job, s, with(false, false, 1));
        auto two = verify::explore(job, s, with(false, false, 3));
        EXPECT_EQ(one.states, two.states);
        EXPECT_EQ(one.transitions, two.transitions);
        EXPECT_EQ(one.finished, two.finished);
        EXPECT_EQ(one.max_depth, two.max_depth);
        EXPECT_EQ(two.threads, 3u);
    }
    Job broken = parse_ok(slurp(source_path("models/broken-runtime/failure-then-loss.job")));
    for (const auto& s : scenario_space(broken)) {
        auto one = verify::explore(broken, s, with(true, false, 1));
        auto two = verify::explore(broken, s, with(true, false, 2));
        ASSERT_EQ(one.violation.has_value(), two.violation.has_value());
        if (one.violation) {
            EXPECT_EQ(one.violation->property, two.violation->property);
            EXPECT_EQ(one.violation->events.size(), two.violation->events.size());
        }
    }
}

TEST(Search, TheBoundsEndTheSearchIncompleteAndSayWhich) {
    Job job = parse_ok(lines_job(2, 2));
    verify::ExploreOptions o;
    o.max_memory = 1; // below what the process holds already
    auto r = verify::explore(job, full_scenario(job), o);
    EXPECT_FALSE(r.complete);
    EXPECT_NE(r.stopped.find("memory bound"), std::string::npos) << r.stopped;
    EXPECT_FALSE(r.violation);
    verify::ExploreOptions few;
    few.max_states = 100;
    auto b = verify::explore(job, full_scenario(job), few);
    EXPECT_FALSE(b.complete);
    EXPECT_NE(b.stopped.find("state bound"), std::string::npos) << b.stopped;
    EXPECT_GT(verify::default_memory_bound(), std::size_t{1} << 28);
    verify::ExploreOptions late;
    late.deadline = std::chrono::steady_clock::now(); // passed by the first check
    auto t = verify::explore(job, full_scenario(job), late);
    EXPECT_FALSE(t.complete);
    EXPECT_NE(t.stopped.find("time bound"), std::string::npos) << t.stopped;
    EXPECT_FALSE(t.violation);
    EXPECT_LT(t.states, verify::explore(job, full_scenario(job)).states);
    auto sets = verify::minimal_failure_sets(job, full_scenario(job), late);
    EXPECT_FALSE(sets.complete);
}

// --max-time: one deadline for every search of the run; what it stopped is
// incomplete, never "holds", and the bound is named
TEST(Search, VerifyUnderATimeBoundIsIncompleteAndSaysSo) {
    const std::string file = write_temp("timed.job", lines_job(3, 3)); // 12.7 s of search
    auto r = cli_run(
        {"verify", file, "--engine", "explore", "--max-time", "1s", "--no-progress", "-j1"});
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.out.find("INCOMPLETE"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("the time bound (--max-time)"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("all properties hold"), std::string::npos) << r.out;
    auto js = cli_run({"verify", file, "--engine", "explore", "--max-time", "1s", "--no-progress",
                       "-j1", "--json"});
    EXPECT_EQ(js.code, 1);
    auto j = nlohmann::json::parse(js.out);
    EXPECT_EQ(j["result"], "incomplete"); // not violated: nothing was found
    EXPECT_EQ(j["verdict"], "failed");    // the exit status: not established
    EXPECT_NE(j["why"].get<std::string>().find("the time bound (--max-time)"), std::string::npos)
        << j["why"];
    verify::VerifyOptions vo;
    vo.spin = false;
    vo.max_seconds = 0.5;
    vo.threads = 1;
    auto report = verify::verify_job(parse_ok(lines_job(3, 3)), vo);
    EXPECT_FALSE(report.complete);
    EXPECT_FALSE(report.failure_sets_complete);
    EXPECT_EQ(report.verdict, verify::Verdict::incomplete);
    for (const char* bad : {"soon", "-5s", "0", "10y", "0x2", "+5", " 5", "5s ", "1e-9", "1e99",
                            "5ms", "1h30m", ""}) {
        auto u = cli_run({"verify", file, "--engine", "explore", "--max-time", bad});
        EXPECT_EQ(u.code, 2) << bad << ": " << u.err;
        EXPECT_NE(u.err.find("--max-time"), std::string::npos) << u.err;
    }
}

TEST(Search, VerifyReportsTheFiguresAndTheReductions) {
    const std::string file = write_temp("sym.job", lines_job(1, 2, true));
    auto r = cli_run({"verify", file, "--engine", "explore", "--json", "--no-progress"});
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    auto js = nlohmann::json::parse(r.out);
    ASSERT_FALSE(js["scenarios"].empty());
    for (const auto& row : js["scenarios"]) {
        const auto& e = row["engines"]["explore"];
        EXPECT_GT(e["states"].get<std::size_t>(), 0u);
        EXPECT_GT(e["transitions"].get<std::size_t>(), 0u);
        // at least a word of key a state; small searches pay for a whole 64 KB arena block
        EXPECT_GE(e["bytes_per_state"].get<double>(), 4.0);
        EXPECT_EQ(e["threads"].get<unsigned>(), 1u); // 12 scenarios: in parallel, one worker each
        EXPECT_EQ(e["reductions"], nlohmann::json::array({"symmetry", "dead-tasks"}));
    }
    auto plain =
        cli_run({"verify", file, "--engine", "explore", "--json", "--no-reduction", "--compact"});
    ASSERT_EQ(plain.code, 0) << plain.out << plain.err;
    auto jp = nlohmann::json::parse(plain.out);
    EXPECT_EQ(jp["scenarios"][0]["engines"]["explore"]["reductions"],
              nlohmann::json::array({"hash-compaction"}));
    EXPECT_GT(jp["scenarios"][0]["engines"]["explore"]["omission_probability"].get<double>(), 0.0);
}

TEST(Search, VerifyUnderATinyMemoryBoundIsIncompleteNotKilled) {
    const std::string file = write_temp("mem.job", lines_job(1, 2));
    auto r = cli_run({"verify", file, "--engine", "explore", "--max-memory", "1K"});
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.out.find("INCOMPLETE"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("memory bound"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("unknown: a search was incomplete"), std::string::npos) << r.out;
    auto bad = cli_run({"verify", file, "--engine", "explore", "--max-memory", "lots"});
    EXPECT_EQ(bad.code, 2) << bad.out << bad.err;
    EXPECT_NE(bad.err.find("--max-memory"), std::string::npos);
}

TEST(Search, SpinCountsAreComparedOnlyWithoutReductions) {
    if (verify::spin_missing())
        GTEST_SKIP() << "SPIN is not installed";
    const std::string file =
        write_temp("spin.job", "job \"j\"\nactor H human\nactor R1 robot\nactor R2 robot\n"
                               "task A \"a\" by any robot\ntask B \"b\" by any robot\n"
                               "task C \"c\" by H after A & B final\n");
    auto reduced = cli_run({"verify", file});
    EXPECT_EQ(reduced.code, 0) << reduced.out << reduced.err;
    EXPECT_NE(reduced.out.find("not compared"), std::string::npos) << reduced.out;
    auto exact = cli_run({"verify", file, "--no-reduction"});
    EXPECT_EQ(exact.code, 0) << exact.out << exact.err;
    EXPECT_NE(exact.out.find("(the explorer's"), std::string::npos) << exact.out;
}

} // namespace

namespace {

TEST(Search, ObserveRunningIsObserveWithoutTheNameLookup) {
    Job job = parse_ok(slurp(source_path("models/casing-assembly.job")));
    auto st = start(job, full_scenario(job));
    ASSERT_TRUE(st.ok());
    State s = schedule(st.value()).state;
    std::size_t checked = 0;
    for (NodeId x = 0; x < s.node_count(); ++x) {
        const std::string name(node_name(s, x));
        if (s.status(x) != Status::running) {
            auto bad = observe_running(s, x);
            ASSERT_FALSE(bad.ok());
            EXPECT_NE(bad.error().message.find(name + " is not running"), std::string::npos);
            continue;
        }
        ++checked;
        auto by_name = observe(s, Succeeded{name});
        auto by_node = observe_running(s, x);
        ASSERT_TRUE(by_name.ok() && by_node.ok());
        EXPECT_TRUE(by_name.value() == by_node.value());
        for (FailureKind k : {FailureKind::restorable, FailureKind::non_restorable}) {
            auto f_name = observe(s, Failed{name, k});
            auto f_node = observe_running(s, x, k);
            ASSERT_TRUE(f_name.ok() && f_node.ok());
            EXPECT_TRUE(f_name.value() == f_node.value());
        }
    }
    EXPECT_GT(checked, 0u);
    EXPECT_FALSE(observe_running(s, static_cast<NodeId>(s.node_count() + 5)).ok());
}

} // namespace

namespace {

TEST(Search, ProgressIsReportedAsTheSearchGoes) {
    Job job = parse_ok(lines_job(2, 2));
    std::vector<verify::ExploreProgress> seen;
    verify::ExploreOptions o;
    o.progress_interval = 0; // every time the bounds are checked: at least once a BFS level
    o.progress = [&](const verify::ExploreProgress& p) { seen.push_back(p); };
    auto r = verify::explore(job, full_scenario(job), o);
    ASSERT_TRUE(r.complete);
    ASSERT_GE(seen.size(), r.max_depth);
    for (std::size_t i = 1; i < seen.size(); ++i) {
        EXPECT_GE(seen[i].states, seen[i - 1].states);
        EXPECT_GE(seen[i].depth, seen[i - 1].depth);
        EXPECT_GE(seen[i].seconds, seen[i - 1].seconds);
    }
    EXPECT_LE(seen.back().states, r.states);
    EXPECT_GT(seen.back().resident_bytes, 0u);
    // the default: about once a second, so a search this short reports nothing
    std::size_t calls = 0;
    verify::ExploreOptions quiet;
    quiet.progress = [&](const verify::ExploreProgress&) { ++calls; };
    auto q = verify::explore(job, full_scenario(job), quiet);
    if (q.seconds < 0.9)
        EXPECT_EQ(calls, 0u);
}

} // namespace

// ------------------------------------------------ the distributed search

namespace {

// n members as threads of this process: what MPI does between processes, with
// a barrier around each collective step
struct ThreadGroup {
    explicit ThreadGroup(int n) : members(n), sync(n), boxes(n), values(n) {}
    int members;
    std::barrier<> sync;
    std::vector<std::vector<std::vector<std::uint32_t>>> boxes; // [from][to]
    std::vector<std::uint64_t> values;
    std::vector<std::uint32_t> shared;
};

class Member final : public verify::Exchange {
  public:
    Member(ThreadGroup& g, int rank) : g_(g), rank_(rank) {}
    int rank() const override { return rank_; }
    int size() const override { return g_.members; }
    std::vector<std::uint32_t>
    all_to_all(const std::vector<std::vector<std::uint32_t>>& out) override {
        g_.boxes[static_cast<std::size_t>(rank_)] = out;
        g_.sync.arrive_and_wait();
        std::vector<std::uint32_t> in;
        for (const auto& from : g_.boxes)
            in.insert(in.end(), from[static_cast<std::size_t>(rank_)].begin(),
                      from[static_cast<std::size_t>(rank_)].end());
        g_.sync.arrive_and_wait();
        return in;
    }
    std::uint64_t sum(std::uint64_t v) override {
        return reduce(v, [](auto a, auto b) { return a + b; });
    }
    std::uint64_t max(std::uint64_t v) override {
        return reduce(v, [](auto a, auto b) { return std::max(a, b); });
    }
    std::uint64_t min(std::uint64_t v) override {
        return reduce(v, [](auto a, auto b) { return std::min(a, b); });
    }
    std::vector<std::uint32_t> broadcast(std::vector<std::uint32_t> words, int from) override {
        if (rank_ == from)
            g_.shared = words;
        g_.sync.arrive_and_wait();
        words = g_.shared;
        g_.sync.arrive_and_wait();
        return words;
    }

  private:
    template <class Op> std::uint64_t reduce(std::uint64_t v, Op op) {
        g_.values[static_cast<std::size_t>(rank_)] = v;
        g_.sync.arrive_and_wait();
        std::uint64_t r = g_.values[0];
        for (std::size_t i = 1; i < g_.values.size(); ++i)
            r = op(r, g_.values[i]);
        g_.sync.arrive_and_wait();
        return r;
    }
    ThreadGroup& g_;
    int rank_;
};

// explore_distributed by n members at once (each with a job of its own); every result
std::vector<verify::ExploreResult> distributed(const std::string& text, const Scenario& s,
                                               const verify::ExploreOptions& o, int n) {
    ThreadGroup group(n);
    std::vector<verify::ExploreResult> results(static_cast<std::size_t>(n));
    std::vector<std::thread> threads;
    for (int r = 0; r < n; ++r)
        threads.emplace_back([&, r] {
            Job job = parse_ok(text);
            Member me(group, r);
            results[static_cast<std::size_t>(r)] = verify::explore_distributed(job, s, o, me);
        });
    for (auto& t : threads)
        t.join();
    return results;
}

TEST(Distributed, ThreeMembersFindTheStatesOfOneProcessAndAgree) {
    // recovery copies (their names differ in the order members meet them), symmetric
    // robots, optional actors: every state has one owner and one key everywhere
    for (const std::string& text :
         {lines_job(2, 2), slurp(source_path("models/casing-assembly.job"))}) {
        Job job = parse_ok(text);
        for (int reductions : {0, 1, 2}) // none, symmetry, symmetry and dead tasks
            for (const auto& s : scenario_space(job)) {
                const auto o = with(reductions > 0, false, 1, reductions > 1);
                auto one = verify::explore(job, s, o);
                auto single = verify::explore_distributed(job, s, o, *verify::single_exchange());
                EXPECT_EQ(single.states, one.states);
                auto three = distributed(text, s, o, 3);
                for (const auto& r : three) {
                    EXPECT_EQ(r.states, one.states)
                        << describe(job, s) << " reductions " << reductions;
                    EXPECT_EQ(r.dead_tasks, reductions > 1);
                    EXPECT_EQ(r.transitions, one.transitions);
                    EXPECT_EQ(r.finished, one.finished);
                    EXPECT_EQ(r.max_depth, one.max_depth);
                    EXPECT_EQ(r.violation.has_value(), one.violation.has_value());
                    EXPECT_TRUE(r.complete);
                }
            }
    }
}

TEST(Distributed, ASeededBugIsFoundWithAShortestCounterexampleThatReplays) {
    const std::string text = slurp(source_path("models/broken-runtime/failure-then-loss.job"));
    Job job = parse_ok(text);
    std::size_t found = 0;
    for (const auto& s : scenario_space(job)) {
        auto one = verify::explore(job, s, with(true, false, 1, true));
        auto three = distributed(text, s, with(true, false, 1, true), 3);
        for (const auto& r : three) {
            ASSERT_EQ(r.violation.has_value(), one.violation.has_value());
            if (!one.violation)
                continue;
            EXPECT_EQ(r.violation->property, one.violation->property);
            EXPECT_EQ(r.violation->events.size(), one.violation->events.size()); // both shortest
            EXPECT_EQ(r.violation->events.size(),
                      three[0].violation->events.size()); // one answer for all
            auto rep = verify::replay_events(job, s, r.violation->events, 2);
            EXPECT_TRUE(rep.fits);
            EXPECT_FALSE(rep.finished);
            ++found;
        }
    }
    EXPECT_EQ(found, 3u); // in one scenario, by each member
}

TEST(Distributed, AStateBoundStopsEveryMemberIncomplete) {
    const std::string text = lines_job(2, 2);
    Job job = parse_ok(text);
    auto o = with(false);
    o.max_states = 50;
    for (const auto& r : distributed(text, full_scenario(job), o, 2)) {
        EXPECT_FALSE(r.complete);
        EXPECT_FALSE(r.violation);
        EXPECT_NE(r.stopped.find("bound"), std::string::npos) << r.stopped;
    }
}

} // namespace

namespace {

TEST(Distributed, VerifyMpiNeedsTheExplorerAndSaysWhenItWasBuiltWithoutOpenMpi) {
    const std::string casing = source_path("models/casing-assembly.job");
    // SPIN does not spread: --mpi with another engine is a usage error, before MPI starts
    auto both = cli_run({"verify", casing, "--mpi"});
    EXPECT_EQ(both.code, 2);
#if HRCPLAN_HAVE_MPI
    EXPECT_NE(both.err.find("add --engine explore"), std::string::npos) << both.err;
    EXPECT_NE(cli_run({"verify", "--help"}).out.find("mpirun -np N"), std::string::npos);
#else
    EXPECT_NE(both.err.find("built without Open MPI"), std::string::npos) << both.err;
    auto plain = cli_run({"verify", casing, "--engine", "explore", "--mpi"});
    EXPECT_EQ(plain.code, 2);
    EXPECT_NE(plain.err.find("built without Open MPI"), std::string::npos) << plain.err;
    EXPECT_NE(cli_run({"verify", "--help"})
                  .out.find("not available: this hrcplan was built without Open MPI"),
              std::string::npos);
#endif
}

} // namespace
