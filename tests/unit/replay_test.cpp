// hrcplan replay: what simulate --json writes is valid for every model in every
// scenario; each planted mistake in tests/replay/ is rejected with its rule.
#include "test_util.hpp"

#include "cli/commands.hpp"
#include "cli_run.hpp"

#include <hrcplan/scenario.hpp>
#include <hrcplan/verify/checks.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

std::string temp_file(const std::string& name, const std::string& text) {
    auto p = std::filesystem::temp_directory_path() /
             ("hrcplan-replay-" + std::to_string(::getpid()) + "-" + name);
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
}

// --level/--without options that give scenario s
std::vector<std::string> scenario_args(const Job& job, const Scenario& s) {
    std::vector<std::string> args;
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        if (!s.present[a])
            args.insert(args.end(), {"--without", job.actor(a).name});
        else if (job.actor(a).kind == ActorKind::human)
            args.insert(args.end(),
                        {"--level", job.actor(a).name + "=" + std::to_string(s.level[a])});
    }
    return args;
}

TEST(Replay, WhatSimulateWritesIsValidForEveryModelInEveryScenario) {
    int runs = 0;
    for (const auto& entry : std::filesystem::directory_iterator(source_path("models"))) {
        if (entry.path().extension() != ".job")
            continue;
        std::string file = entry.path().string();
        Job job = parse_ok(slurp(file));
        for (const Scenario& s : scenario_space(job, 256)) {
            if (!verify::feasible(job, s))
                continue;
            std::vector<std::string> args{"simulate", file, "--json"};
            auto more = scenario_args(job, s);
            args.insert(args.end(), more.begin(), more.end());
            CliRun sim = cli_run(args);
            ASSERT_EQ(sim.code, 0) << file << " " << describe(job, s) << "\n" << sim.err;
            std::string trace = temp_file("run.jsonl", sim.out);
            CliRun r = cli_run({"replay", file, trace});
            EXPECT_EQ(r.code, 0) << file << " " << describe(job, s) << "\n" << r.out << r.err;
            EXPECT_NE(r.out.find("valid for"), std::string::npos);
            // the trace carries its scenario: replay checks it there
            EXPECT_NE(r.out.find("scenario " + describe(job, s) + " "), std::string::npos) << r.out;
            ++runs;
        }
    }
    EXPECT_GE(runs, 20);
}

TEST(Replay, EveryPlantedMistakeIsRejectedWithItsRule) {
    int cases = 0;
    for (const auto& entry : std::filesystem::directory_iterator(source_path("tests/replay"))) {
        std::string file = entry.path().string();
        std::string text = slurp(file);
        ASSERT_EQ(text.rfind("# expect: ", 0), 0u) << file;
        std::string rule = text.substr(10, text.find('\n') - 10);
        CliRun r = cli_run({"replay", source_path("models/casing-assembly.job"), file});
        if (rule == "valid") {
            EXPECT_EQ(r.code, 0) << file << r.out << r.err;
            continue;
        }
        EXPECT_EQ(r.code, 1) << file << r.out << r.err;
        // the first line reports the first broken rule
        // on stderr, as every command's diagnostics; stdout stays empty
        std::string first = r.err.substr(0, r.err.find('\n'));
        EXPECT_NE(first.find("error: [" + rule + "]"), std::string::npos) << file << ": " << r.err;
        EXPECT_NE(r.err.find("(the core and Z3 agree)"), std::string::npos);
        EXPECT_EQ(r.out, "") << file;
        ++cases;
    }
    EXPECT_GE(cases, 9);
}

TEST(Replay, MalformedTracesGetPositionsAndExitOne) {
    std::string job = source_path("models/casing-assembly.job");
    auto r = cli_run({"replay", job, temp_file("bad1", "0 1 H T1\n1 4 H NOPE\n")});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find(":2:7: error: the job has no top-level task 'NOPE'"), std::string::npos)
        << r.err;
    r = cli_run({"replay", job, temp_file("bad2", "0 1 H T1\n0 1 H T1\n")});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("T1 is in the trace twice (first at line 1)"), std::string::npos) << r.err;
    r = cli_run(
        {"replay", job,
         temp_file("bad3", "{\"event\":\"start\",\"task\":\"T1\",\"actor\":\"H\",\"time\":0}\n")});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find(":1:1: error: T1 starts but never ends"), std::string::npos) << r.err;
    r = cli_run({"replay", job, temp_file("bad4", "{not json\n")});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("not a JSON object"), std::string::npos);
    r = cli_run({"replay", job, temp_file("bad5", "3 1 H T1\n")});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("the end must be a number >= the start"), std::string::npos);
    // a run with a failure is not a nominal schedule
    CliRun sim = cli_run({"simulate", job, "--fail", "T4=restorable", "--json"});
    r = cli_run({"replay", job, temp_file("failed.jsonl", sim.out)});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("replay checks nominal schedules"), std::string::npos) << r.err;
    EXPECT_EQ(cli_run({"replay", job, "/nonexistent/trace"}).code, 2);
}

TEST(Replay, TheOptionsOverrideTheTracesScenarioAndJsonListsEveryRule) {
    std::string job = source_path("models/casing-assembly.job");
    auto r =
        cli_run({"replay", job, source_path("tests/replay/valid.trace"), "--level", "1", "--json"});
    EXPECT_EQ(r.code, 1);
    auto j = nlohmann::json::parse(r.out);
    EXPECT_FALSE(j["valid"].get<bool>());
    EXPECT_EQ(j["violations"][0]["rule"], "level");
    EXPECT_EQ(j["violations"][0]["tasks"][0], "T14");
    EXPECT_EQ(j["violations"][0]["line"], 9);
}

TEST(Replay, Smt2IsTheQueryZ3Answers) {
    // unsat iff the schedule breaks a rule: checked with the z3 binary when present
    std::string job = source_path("models/casing-assembly.job");
    std::string good = temp_file("good.smt2", ""), bad = temp_file("bad.smt2", "");
    cli_run({"replay", job, source_path("tests/replay/valid.trace"), "--smt2", good});
    cli_run({"replay", job, source_path("tests/replay/precedence.trace"), "--smt2", bad});
    EXPECT_NE(slurp(good).find("(check-sat)"), std::string::npos);
    if (std::system("command -v z3 >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "no z3 binary";
    auto answer = [](const std::string& f) {
        std::string out = temp_file("answer", "");
        EXPECT_EQ(std::system(("z3 " + f + " > " + out).c_str()) >= 0, true);
        std::string a = slurp(out);
        return a.substr(0, a.find('\n'));
    };
    EXPECT_EQ(answer(good), "sat");
    EXPECT_EQ(answer(bad), "unsat");
}

} // namespace
