#include "test_util.hpp"

#include "cli/commands.hpp"
#include "cli/scenario_options.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

struct Run {
    int code;
    std::string out, err;
};

Run hrcplan_cli(std::vector<std::string> args) {
    std::ostringstream out, err;
    int code = cli::run(args, out, err);
    return {code, out.str(), err.str()};
}

std::string temp_file(const std::string& name, const std::string& text) {
    auto p = std::filesystem::temp_directory_path() /
             ("hrcplan-cli-" + std::to_string(::getpid()) + "-" + name);
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
}

TEST(Cli, CheckCleanModelsExitsZeroWithASummary) {
    auto r = hrcplan_cli({"check", source_path("models/casing-assembly.job"),
                          source_path("models/gearbox-assembly.job")});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(
        r.out.find(
            "casing-assembly.job: ok: 15 tasks, 2 actors, 4 scenarios, every scenario feasible"),
        std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("gearbox-assembly.job: ok: 42 tasks"), std::string::npos);
}

TEST(Cli, CheckErrorsExitOne) {
    auto r = hrcplan_cli({"check", source_path("models/casing-assembly.job"),
                          source_path("models/broken/cycle.job")});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("error: precedence cycle"), std::string::npos);
}

TEST(Cli, UnreadableFileExitsTwo) {
    auto r = hrcplan_cli({"check", "/nonexistent/x.job"});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("cannot read /nonexistent/x.job"), std::string::npos);
}

TEST(Cli, UsageErrorsExitTwo) {
    EXPECT_EQ(hrcplan_cli({}).code, 2);
    EXPECT_EQ(hrcplan_cli({"frobnicate"}).code, 2);
    EXPECT_EQ(hrcplan_cli({"check"}).code, 2);
    EXPECT_EQ(hrcplan_cli({"check", "--bogus", "x"}).code, 2);
    EXPECT_EQ(hrcplan_cli({"--help"}).code, 0);
}

TEST(Cli, JsonDiagnostics) {
    auto r = hrcplan_cli({"check", "--json", source_path("models/broken/several-finals.job")});
    EXPECT_EQ(r.code, 1);
    auto j = nlohmann::json::parse(r.out);
    ASSERT_TRUE(j.is_array());
    ASSERT_EQ(j.size(), 1u);
    EXPECT_EQ(j[0]["file"], source_path("models/broken/several-finals.job"));
    EXPECT_EQ(j[0]["line"], 4);
    EXPECT_EQ(j[0]["column"], 32);
    EXPECT_EQ(j[0]["severity"], "error");
    EXPECT_EQ(j[0]["code"], "several-finals");
    EXPECT_EQ(j[0]["message"], "T2 is marked final, but T1 already is: exactly one task is final");
}

// every command with --json answers a job that does not parse in JSON too, on
// stdout, with check --json's diagnostics; the text stays on stderr
TEST(Cli, JsonCommandsReportAnInvalidJobInJson) {
    const std::string file =
        temp_file("bad-json.job", "job \"x\"\nactor H human\ntask A \"a\" by H after\n");
    const std::string trace = temp_file("bad-json.trace", "");
    for (std::vector<std::string> args : {std::vector<std::string>{"verify", file, "--json"},
                                          {"simulate", file, "--json"},
                                          {"schedule", file, "--json"},
                                          {"replay", file, trace, "--json"}}) {
        auto r = hrcplan_cli(args);
        EXPECT_EQ(r.code, 1) << args[0];
        auto j = nlohmann::json::parse(r.out);
        EXPECT_EQ(j["verdict"], "failed") << args[0];
        EXPECT_EQ(j["file"], file) << args[0];
        ASSERT_EQ(j["diagnostics"].size(), 1u) << args[0];
        EXPECT_EQ(j["diagnostics"][0]["line"], 4) << args[0];
        EXPECT_EQ(j["diagnostics"][0]["column"], 1) << args[0];
        EXPECT_EQ(j["diagnostics"][0]["severity"], "error") << args[0];
        EXPECT_NE(r.err.find(file + ":4:1: error:"), std::string::npos) << r.err;
        args.pop_back(); // without --json: nothing on stdout
        EXPECT_EQ(hrcplan_cli(args).out, "") << args[0];
    }
}

TEST(Cli, WerrorTurnsWarningsIntoErrors) {
    std::string f =
        temp_file("warn.job", "job \"x\"\nactor R robot\ntask A \"a\" by R level 2 final\n");
    EXPECT_EQ(hrcplan_cli({"check", f}).code, 0);
    auto r = hrcplan_cli({"check", "--werror", f});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("error: level 2 on robot task A"), std::string::npos) << r.err;
}

TEST(Cli, FmtPrintsCanonicalTextAndCheckTellsWhetherItIs) {
    std::string f = temp_file("fmt.job", "job \"x\"\nactor H   human\ntask A \"a\"   by H final\n");
    auto r = hrcplan_cli({"fmt", f});
    EXPECT_EQ(r.code, 0);
    EXPECT_EQ(r.out, "job \"x\"\n\nactor H human\n\ntask A \"a\" by H final\n");
    EXPECT_EQ(hrcplan_cli({"fmt", "--check", f}).code, 1);
    EXPECT_EQ(hrcplan_cli({"fmt", "-i", f}).code, 0);
    EXPECT_EQ(hrcplan_cli({"fmt", "--check", f}).code, 0);
    EXPECT_EQ(slurp(f), r.out);
}

TEST(Cli, SimulateExitCodesAndOptionErrors) {
    std::string job = source_path("models/casing-assembly.job");
    EXPECT_EQ(hrcplan_cli({"simulate", job}).code, 0);
    auto r = hrcplan_cli({"simulate", job, "--fail", "T99=restorable"});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("the job has no task 'T99'"), std::string::npos) << r.err;
    EXPECT_EQ(hrcplan_cli({"simulate", job, "--fail", "T4.restore1.ask=restorable", "--fail",
                           "T4=restorable"})
                  .code,
              0);
    EXPECT_EQ(hrcplan_cli({"simulate", job, "--without", "H"}).code, 2);
    EXPECT_EQ(hrcplan_cli({"simulate", job, "--level", "H=5"}).code, 2);
    // a level for an actor the same command leaves out: which one was meant?
    const std::string gearbox = source_path("models/gearbox-assembly.job");
    for (const char* command : {"simulate", "verify", "schedule", "check"}) {
        auto both = hrcplan_cli({command, gearbox, "--level", "H2=1", "--without", "H2"});
        if (std::string(command) == "check") { // check takes no scenario options
            EXPECT_EQ(both.code, 2);
            continue;
        }
        EXPECT_EQ(both.code, 2) << command;
        EXPECT_NE(both.err.find("--level H2=1: H2 is absent (--without H2): give one of the two"),
                  std::string::npos)
            << command << ": " << both.err;
    }
    EXPECT_EQ(hrcplan_cli({"simulate", gearbox, "--level", "1", "--without", "H2"}).code, 0);
    EXPECT_EQ(hrcplan_cli({"simulate", job, "--lose", "R@soon"}).code, 2);
    EXPECT_EQ(hrcplan_cli({"simulate", source_path("models/broken/cycle.job")}).code, 1);
    // blocked: the robot's only task fails for good and nothing corrects it
    std::string f =
        temp_file("block.job", "job \"x\"\nactor H human\nactor R robot\ntask A \"a\" by R\n"
                               "task F \"f\" by H after A final\n");
    auto b = hrcplan_cli({"simulate", f, "--fail", "A=non_restorable"});
    EXPECT_EQ(b.code, 1);
    EXPECT_NE(b.out.find("blocked at 1: final task F cannot be reached: A failed"),
              std::string::npos)
        << b.out;
}

TEST(Cli, ScheduleOptimalPrintsTheMinimumBesideTheOnlineMakespan) {
    auto r = hrcplan_cli(
        {"schedule", source_path("models/casing-assembly.job"), "--level", "2", "--optimal"});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("makespan 21 (minimum, proven by Z3); the online scheduler: 21"),
              std::string::npos)
        << r.out;
    auto j = hrcplan_cli(
        {"schedule", source_path("models/casing-assembly-parallel.job"), "--optimal", "--json"});
    auto v = nlohmann::json::parse(j.out);
    EXPECT_EQ(v["feasible"], true);
    EXPECT_EQ(v["optimal"], true);
    EXPECT_LE(v["makespan"].get<double>(), v["online_makespan"].get<double>());
}

// Durations go to Z3 in thousandths: 3,000,000 s is 3e9 of them, beyond 32 bits. A
// 32-bit encoding wrapped it to a negative number and "proved" a makespan of 1.
TEST(Cli, ScheduleTakesDurationsBeyond32BitsOfThousandths) {
    const std::string f = temp_file("long.job", "job \"long\"\nactor H human\n"
                                                "task A \"a\" by H duration 3000000\n"
                                                "task F \"f\" by H after A duration 1 final\n");
    auto r = hrcplan_cli({"schedule", f, "--optimal"});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("makespan 3000001 (minimum, proven by Z3); the online scheduler: 3000001"),
              std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("3000000  3000001  H"), std::string::npos) << r.out; // not 3e+06
    const std::string g =
        temp_file("longest.job", "job \"longest\"\nactor H human\n"
                                 "task A \"a\" by H duration 1000000000\n"
                                 "task F \"f\" by H after A duration 0.001 final\n");
    auto big = hrcplan_cli({"schedule", g, "--optimal", "--json"});
    ASSERT_EQ(big.code, 0) << big.err;
    auto v = nlohmann::json::parse(big.out);
    EXPECT_DOUBLE_EQ(v["makespan"].get<double>(), 1000000000.001);
    auto smt = hrcplan_cli({"export", f, "--format", "smt2"});
    EXPECT_NE(smt.out.find("3000000000"), std::string::npos) << smt.out;
    // times print in thousandths, in full, without floating-point noise
    EXPECT_EQ(cli::format_number(3e6), "3000000");
    EXPECT_EQ(cli::format_number(0.0009999275207519531), "0.001");
    EXPECT_EQ(cli::format_number(1999999999.9980001), "1999999999.998");
    EXPECT_EQ(cli::format_number(12.25), "12.25");
    EXPECT_EQ(cli::format_number(-0.0001), "0");
}

TEST(Cli, ScheduleOfAnInfeasibleScenarioNamesTheReasonsFromTheUnsatCore) {
    auto r = hrcplan_cli({"schedule", source_path("models/broken/infeasible-scenario.job"),
                          "--without", "R", "--level", "1"});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.out.find("no schedule: T2 needs R (absent); T3 needs level 2"), std::string::npos)
        << r.out;
}

TEST(Cli, ScheduleWritesSmtLibThatZ3AnswersTheSameWay) {
    for (auto [args, expect] : std::vector<std::pair<std::vector<std::string>, std::string>>{
             {{"--level", "2"}, "sat"}, {{"--without", "R", "--level", "1"}, "unsat"}}) {
        std::string path = temp_file("query.smt2", "");
        std::vector<std::string> call{
            "schedule", source_path("models/broken/infeasible-scenario.job"), "--smt2", path};
        call.insert(call.end(), args.begin(), args.end());
        hrcplan_cli(call);
        std::string answer;
        FILE* p = ::popen(("z3 " + path + " 2>&1").c_str(), "r");
        ASSERT_NE(p, nullptr);
        char buf[256];
        while (std::fgets(buf, sizeof buf, p))
            answer += buf;
        ::pclose(p);
        EXPECT_EQ(answer.substr(0, answer.find('\n')), expect) << answer;
    }
}

TEST(Cli, FmtOfABrokenFileExitsOneWithDiagnostics) {
    auto r = hrcplan_cli({"fmt", source_path("models/broken/syntax.job")});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("syntax.job:4:17: error: expected 'by'"), std::string::npos) << r.err;
}

} // namespace

namespace {

TEST(Cli, CheckScenariosListsZ3sVerdictAndWitnessBesideTheFixpoint) {
    auto r =
        hrcplan_cli({"check", source_path("models/broken/infeasible-scenario.job"), "--scenarios"});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(
        r.out.find("scenario without R, H at level 1: infeasible (Z3 and the fixpoint agree)"),
        std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("scenario H at level 2: feasible (Z3 and the fixpoint agree); witness, "
                         "makespan 3: T1 H@0"),
              std::string::npos)
        << r.out;
    // the reason comes from Z3's unsat core: the inadmissible tasks and the rules that tie them to
    // T4 (a diagnostic: on standard error)
    EXPECT_NE(
        r.err.find(
            "T2 needs R (absent); T3 needs level 2; by the rules T4 comes after T2 | T3, the final "
            "task T4 must be done (Z3's unsat core)"),
        std::string::npos)
        << r.err;
}

TEST(Cli, CheckSmt2WritesOneQueryPerScenarioThatZ3Answers) {
    auto dir =
        std::filesystem::temp_directory_path() / ("hrcplan-smt2-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    auto r = hrcplan_cli(
        {"check", source_path("models/broken/infeasible-scenario.job"), "--smt2", dir.string()});
    EXPECT_EQ(r.code, 1);
    std::vector<std::string> files;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        files.push_back(e.path().filename().string());
    std::sort(files.begin(), files.end());
    ASSERT_EQ(files.size(), 4u);
    EXPECT_EQ(files[3], "infeasible-scenario.scenario4.smt2");
    if (std::system("command -v z3 >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "no z3 binary";
    for (int i = 1; i <= 4; ++i) {
        auto out = dir / "answer";
        auto file = dir / ("infeasible-scenario.scenario" + std::to_string(i) + ".smt2");
        ASSERT_GE(std::system(("z3 " + file.string() + " > " + out.string()).c_str()), 0);
        std::string answer = slurp(out.string());
        // scenario 4 (without R, H at level 1) is the infeasible one
        EXPECT_EQ(answer.substr(0, answer.find('\n')), i == 4 ? "unsat" : "sat") << file;
    }
    std::filesystem::remove_all(dir);
}

} // namespace
