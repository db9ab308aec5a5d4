// Hostile input and faults at the edges (issue 15): the event codec takes only
// values that fit their type exactly, the journal detects corruption and is
// locked, and the command line's numbers, inputs and outputs are checked.
// These tests use only what main already had (the binary, cli::run, the driver),
// so that each one can be seen failing there.
#include "cli_run.hpp"
#include "run_support.hpp"

#include "cli/commands.hpp"
#include "cli/driver.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <sys/resource.h>
#include <thread>

using namespace hrcplan;
using namespace hrcplan::testing;
namespace fs = std::filesystem;

#if defined(__SANITIZE_ADDRESS__)
#define HRCPLAN_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HRCPLAN_UNDER_ASAN 1
#endif
#endif

namespace {

#ifdef HRCPLAN_UNDER_ASAN
constexpr int slow = 8; // the sanitizers' Debug build: time limits scaled
#else
constexpr int slow = 1;
#endif

const std::string casing = source_path("models/casing-assembly.job");

std::string temp_path(const std::string& name) {
    return (fs::temp_directory_path() /
            ("hrcplan-edges-" + std::to_string(::getpid()) + "-" + name))
        .string();
}

std::string message_of(const nlohmann::json& j) {
    auto e = cli::parse_event(j);
    return e.ok() ? std::string("(accepted)") : e.error().message;
}

// ------------------------------------------------------------------ the codec

TEST(Codec, ALevelOutsideIntIsAnErrorNotALevelNarrowedToFit) {
    auto j = nlohmann::json::parse(R"({"event":"level_changed","human":"H","level":4294967297})");
    EXPECT_NE(message_of(j).find("\"level\" 4294967297 is out of range"), std::string::npos)
        << message_of(j);
    j["level"] = -4294967295LL;
    EXPECT_FALSE(cli::parse_event(j).ok());
    j["level"] = 2.0;
    EXPECT_NE(message_of(j).find("\"level\" must be an integer"), std::string::npos)
        << message_of(j);
    j["level"] = 2;
    EXPECT_TRUE(cli::parse_event(j).ok());
}

TEST(Codec, AFailureKindIsExactlyTheStringRestorableOrNonRestorable) {
    for (const char* kind :
         {"5", "null", "[]", "{}", "true", "\"Restorable\"", "\"non-restorable\""}) {
        auto j = nlohmann::json::parse(std::string(R"({"event":"failed","task":"T4","kind":)") +
                                       kind + "}");
        EXPECT_NE(message_of(j).find("\"kind\""), std::string::npos)
            << kind << ": " << message_of(j);
    }
    // no default either: a failure says which it is
    EXPECT_NE(
        message_of(nlohmann::json::parse(R"({"event":"failed","task":"T4"})")).find("\"kind\""),
        std::string::npos);
    EXPECT_TRUE(cli::parse_event(nlohmann::json::parse(
                                     R"({"event":"failed","task":"T4","kind":"non_restorable"})"))
                    .ok());
}

TEST(Codec, AnUnknownFieldIsAnErrorSoThatATypoIsNotADefault) {
    auto j = nlohmann::json::parse(
        R"({"event":"failed","task":"T4","kine":"non_restorable","kind":"restorable"})");
    EXPECT_EQ(message_of(j), "unknown field \"kine\" in a \"failed\" event");
    EXPECT_FALSE(
        cli::parse_event(nlohmann::json::parse(R"({"event":"succeeded","task":"T1","time":3})"))
            .ok());
}

TEST(Codec, AnErrorNamesAHugeValueOnlyByItsStart) {
    nlohmann::json j{{"event", "succeeded"}, {"task", nlohmann::json::array()}};
    for (int i = 0; i < 10000; ++i)
        j["task"].push_back("\xC3\xA9t\xC3\xA9"); // été: a cut must not split a code point
    auto m = message_of(j);
    EXPECT_LT(m.size(), 120u) << m.substr(0, 200);
    EXPECT_NO_THROW(static_cast<void>(nlohmann::json(m).dump()));
}

TEST(Codec, AValueOfTheWrongJsonTypeIsAnErrorNamingTheField) {
    EXPECT_EQ(message_of(nlohmann::json::parse(R"({"event":"succeeded","task":5})")),
              "\"task\" must be a string, not 5");
    EXPECT_EQ(message_of(nlohmann::json::parse(R"({"event":7})")),
              "\"event\" must be a string, not 7");
    EXPECT_EQ(message_of(nlohmann::json::parse(R"({"event":"actor_lost","actor":["R"]})")),
              "\"actor\" must be a string, not [\"R\"]");
    EXPECT_EQ(
        message_of(nlohmann::json::parse(R"({"event":"level_changed","human":null,"level":1})")),
        "\"human\" must be a string, not null");
}

// --------------------------------------------------------------- the driver

struct InProcess {
    std::vector<nlohmann::json> out;
    cli::Driver driver{[this](const nlohmann::json& j) { out.push_back(j); }};
    std::ostringstream err;
    int rc = -1;
    explicit InProcess(cli::DriverOptions o) { rc = driver.open(o, err); }
    std::vector<nlohmann::json> feed(const std::string& line) {
        std::size_t from = out.size();
        driver.feed(line, ++number);
        return {out.begin() + static_cast<std::ptrdiff_t>(from), out.end()};
    }
    std::size_t number = 0;
};

cli::DriverOptions casing_options(const std::string& journal = "", bool resume = false) {
    cli::DriverOptions o;
    o.file = casing;
    o.journal_path = journal;
    o.resume = resume;
    return o;
}

TEST(Driver, IdsAreComparedAsJsonValuesTypeAndAll) {
    InProcess p(casing_options());
    ASSERT_EQ(p.rc, 0) << p.err.str();
    EXPECT_EQ(p.feed(R"({"event":"succeeded","task":"T1","id":"1"})").front()["event"], "accepted");
    EXPECT_EQ(p.feed(R"({"event":"succeeded","task":"T2","id":1})").front()["event"],
              "accepted"); // not "1"
    EXPECT_EQ(
        p.feed(R"({"event":"succeeded","task":"T3","id":18446744073709551615})").front()["event"],
        "accepted");
    auto four =
        p.feed(R"({"event":"failed","task":"T4","kind":"restorable","id":-1})"); // not 2^64 - 1
    ASSERT_FALSE(four.empty());
    EXPECT_EQ(four.front()["event"], "accepted") << four.front().dump();
}

TEST(Driver, AnIdReusedForAnotherEventIsAnErrorAndChangesNothing) {
    InProcess p(casing_options());
    ASSERT_EQ(p.rc, 0);
    EXPECT_EQ(p.feed(R"({"event":"succeeded","task":"T1","id":"e1"})").front()["event"],
              "accepted");
    auto reused = p.feed(R"({"event":"succeeded","task":"T2","id":"e1"})");
    ASSERT_EQ(reused.size(), 1u);
    EXPECT_EQ(reused[0]["event"], "error");
    EXPECT_EQ(reused[0]["id"], "e1");
    EXPECT_NE(reused[0]["message"].get<std::string>().find("already used for another event"),
              std::string::npos);
    // the same event again is still a repeat, and T2 still runs
    EXPECT_EQ(p.feed(R"({"task":"T1","event":"succeeded","id":"e1"})").front()["event"],
              "duplicate");
    auto two = p.feed(R"({"event":"succeeded","task":"T2","id":"e2"})");
    EXPECT_EQ(two.front()["event"], "accepted");
}

TEST(Driver, AfterTheJobIsFinishedEveryEventIsAnErrorAndIsNotJournaled) {
    std::string journal = temp_path("finished.journal");
    fs::remove(journal);
    InProcess p(casing_options(journal));
    ASSERT_EQ(p.rc, 0) << p.err.str();
    auto events = casing_events();
    auto last = nlohmann::json::parse(events.back());
    last["id"] = "last";
    events.back() = last.dump();
    for (const auto& e : events)
        p.feed(e);
    ASSERT_TRUE(p.driver.finished());
    auto size = fs::file_size(journal);
    // the last event delivered again is still a repeat (acknowledged, not applied)
    auto again = p.feed(events.back());
    ASSERT_EQ(again.size(), 1u);
    EXPECT_EQ(again[0]["event"], "duplicate");
    for (const char* e :
         {R"({"event":"actor_lost","actor":"R"})", R"({"event":"actor_joined","actor":"R"})",
          R"({"event":"level_changed","human":"H","level":1})",
          R"({"event":"succeeded","task":"T1"})"}) {
        auto lines = p.feed(e);
        ASSERT_EQ(lines.size(), 1u) << e;
        EXPECT_EQ(lines[0]["event"], "error") << lines[0].dump();
    }
    EXPECT_EQ(fs::file_size(journal), size);
    fs::remove(journal);
}

TEST(Run, ALineLongerThanOneMebibyteIsOneErrorAndTheNextLineStillCounts) {
    Child c({binary(), "run", casing});
    // 128 MiB without a newline, in pieces, then the newline and a good event:
    // in linear time (main searched the whole pending line for its newline on
    // every read of 64 KiB, 128 GiB of searching here)
    auto begin = std::chrono::steady_clock::now();
    std::string chunk(1 << 16, 'x');
    for (int i = 0; i < 2048; ++i)
        ASSERT_EQ(write(c.in, chunk.data(), chunk.size()), static_cast<ssize_t>(chunk.size()));
    c.send("");
    c.send(R"({"event":"succeeded","task":"T1"})");
    c.close_input();
    auto lines = c.lines();
    EXPECT_EQ(c.wait_exit(), 0);
    ASSERT_GE(lines.size(), 4u);
    auto error = nlohmann::json::parse(lines[2]);
    EXPECT_EQ(error["event"], "error");
    EXPECT_EQ(error["line"], 1);
    EXPECT_NE(error["message"].get<std::string>().find("1 MiB"), std::string::npos) << lines[2];
    auto next = nlohmann::json::parse(lines[3]);
    EXPECT_EQ(next["event"], "start");
    EXPECT_EQ(next["task"], "T2");
    EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::seconds(4 * slow));
}

// -------------------------------------------------------------- the journal

// A journal of a complete casing run (with a failure and its recovery), and ids.
std::string complete_journal(const std::string& path) {
    fs::remove(path);
    InProcess p(casing_options(path));
    EXPECT_EQ(p.rc, 0) << p.err.str();
    int n = 0;
    for (const auto& e : casing_events()) {
        auto j = nlohmann::json::parse(e);
        j["id"] = ++n % 2 ? nlohmann::json(n) : nlohmann::json("e" + std::to_string(n));
        p.feed(j.dump());
    }
    EXPECT_TRUE(p.driver.finished());
    return slurp(path);
}

TEST(Journal, ABitFlippedAnywhereInAnAcceptedLineIsRefusedNamingTheLine) {
    // every 7th byte, a different bit each time, end to end through --resume
    // (JournalFormat.EveryBitOfEveryByteFlippedIsDetected tries them all)
    std::string path = temp_path("flip.journal");
    const std::string good = complete_journal(path);
    ASSERT_GT(good.size(), 500u);
    for (std::size_t i = 0; i < good.size(); i += 7) {
        std::string bad = good;
        bad[i] = static_cast<char>(bad[i] ^ (1 << (i % 8)));
        std::ofstream(path, std::ios::binary | std::ios::trunc) << bad;
        InProcess p(casing_options(path, true));
        auto line =
            1 + std::count(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(i), '\n');
        EXPECT_EQ(p.rc, 1) << "byte " << i << " (line " << line << "): " << p.err.str();
        EXPECT_NE(p.err.str().find(path + ":"), std::string::npos)
            << "byte " << i << ": " << p.err.str();
        if (HasFailure())
            break;
    }
    fs::remove(path);
}

TEST(Journal, ResumeRefusesTheJournalOfAnEditedJobFile) {
    std::string job = temp_path("edited.job"), journal = temp_path("edited.journal");
    fs::copy_file(casing, job, fs::copy_options::overwrite_existing);
    fs::remove(journal);
    {
        cli::DriverOptions o = casing_options(journal);
        o.file = job;
        InProcess p(o);
        ASSERT_EQ(p.rc, 0);
        p.feed(R"({"event":"succeeded","task":"T1"})");
    }
    std::ofstream(job, std::ios::app) << "# edited\n";
    cli::DriverOptions o = casing_options(journal, true);
    o.file = job;
    InProcess p(o);
    EXPECT_EQ(p.rc, 1);
    EXPECT_NE(p.err.str().find(
                  journal + ":1: the journal was written for another text of job casing-assembly"),
              std::string::npos)
        << p.err.str();
    fs::remove(job);
    fs::remove(journal);
}

TEST(Journal, AHeaderWithoutFormatOrChecksumIsRefused) {
    // main's journals had neither: a header saying max_failures -5 was taken as it was
    std::string journal = temp_path("old.journal");
    std::ofstream(journal)
        << R"({"job":"casing-assembly","scenario":{"present":["H","R"],"levels":{"H":2,"R":1}},"max_failures":-5})"
        << "\n";
    InProcess p(casing_options(journal, true));
    EXPECT_EQ(p.rc, 1);
    EXPECT_NE(p.err.str().find(journal + ":1: no format version"), std::string::npos)
        << p.err.str();
    fs::remove(journal);
}

TEST(Journal, ATornLastLineIsDroppedAndResumeSaysSo) {
    std::string path = temp_path("torn.journal");
    fs::remove(path);
    {
        InProcess p(casing_options(path));
        p.feed(R"({"event":"succeeded","task":"T1"})");
    }
    std::ofstream(path, std::ios::app) << R"({"event":"succeeded","ta)";
    InProcess p(casing_options(path, true));
    EXPECT_EQ(p.rc, 0) << p.err.str();
    EXPECT_NE(p.err.str().find(path + ":3: dropped the last line"), std::string::npos)
        << p.err.str();
    EXPECT_EQ(p.out.front()["events"], 1);
    fs::remove(path);
}

TEST(Journal, ASecondRunOnALiveJournalFailsAtOnceWithExitTwo) {
    std::string path = temp_path("locked.journal");
    fs::remove(path);
    Child live({binary(), "run", casing, "--journal", path});
    // wait for its first line: by then it holds the journal
    std::string first;
    char ch;
    while (read(live.out, &ch, 1) == 1 && ch != '\n')
        first += ch;
    ASSERT_FALSE(first.empty());
    auto begin = std::chrono::steady_clock::now();
    Child second({binary(), "run", casing, "--journal", path, "--resume"});
    second.close_input();
    second.lines();
    EXPECT_EQ(second.wait_exit(), 2);
    EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::seconds(5 * slow));
    InProcess p(casing_options(path, true));
    EXPECT_EQ(p.rc, 2);
    EXPECT_NE(p.err.str().find("is in use by another hrcplan run"), std::string::npos)
        << p.err.str();
    live.close_input();
    live.lines();
    EXPECT_EQ(live.wait_exit(), 0);
    fs::remove(path);
}

TEST(Journal, AJournalThatCannotBeCutIsAClearErrorWithExitTwo) {
    // /proc/self/cmdline: NUL-separated, no newline at its end, and no file can
    // be truncated there (root may open it for writing). It has no write
    // permission (0444), so it is refused before it is read, as every file nobody
    // may write (exit 2), and no cut is tried
    InProcess p(casing_options("/proc/self/cmdline", true));
    EXPECT_EQ(p.rc, 2) << p.err.str();
    EXPECT_NE(p.err.str().find("no one may write it"), std::string::npos) << p.err.str();
    EXPECT_EQ(p.err.str().find("internal error"), std::string::npos) << p.err.str();
    EXPECT_NE(p.err.str().find("/proc/self/cmdline"), std::string::npos) << p.err.str();
    auto dir = temp_path("journal-dir");
    fs::create_directories(dir);
    InProcess d(casing_options(dir, true));
    EXPECT_EQ(d.rc, 2) << d.err.str();
    EXPECT_NE(d.err.str().find("cannot open " + dir), std::string::npos) << d.err.str();
    fs::remove_all(dir);
    // a device reads forever: it is refused before it is read
    InProcess z(casing_options("/dev/zero", true));
    EXPECT_EQ(z.rc, 2);
    EXPECT_NE(z.err.str().find("/dev/zero is not a regular file"), std::string::npos)
        << z.err.str();
}

// ----------------------------------------------------------- the command line

TEST(CliEdges, ADirectoryAsFileIsUnreadableInputInEveryCommand) {
    auto dir = temp_path("dir.job");
    fs::create_directories(dir);
    for (std::vector<std::string> args : std::vector<std::vector<std::string>>{
             {"check", dir},
             {"fmt", dir},
             {"simulate", dir},
             {"schedule", dir},
             {"verify", dir},
             {"export", dir},
             {"replay", dir, casing},
             {"replay", casing, dir},
             {"export", casing, "--format", "dot", "--trace", dir}}) {
        auto r = cli_run(args);
        EXPECT_EQ(r.code, 2) << args[0] << ": " << r.err;
        EXPECT_NE(r.err.find("cannot read " + dir + ": Is a directory"), std::string::npos)
            << args[0] << ": " << r.err;
    }
    fs::remove_all(dir);
}

TEST(CliEdges, NumericFlagsAreRangeCheckedWithTheFlagNamed) {
    for (std::vector<std::string> args :
         std::vector<std::vector<std::string>>{{"--lose", "R@nan"},
                                               {"--lose", "R@inf"},
                                               {"--lose", "R@-1"},
                                               {"--join", "R@nan"},
                                               {"--max-failures", "-5"},
                                               {"--max-failures", "99999999999"}}) {
        std::vector<std::string> call{"simulate", casing};
        call.insert(call.end(), args.begin(), args.end());
        auto r = cli_run(call);
        EXPECT_EQ(r.code, 2) << args[0] << " " << args[1];
        EXPECT_NE(r.err.find(args[0]), std::string::npos) << r.err;
    }
    for (std::vector<std::string> args : std::vector<std::vector<std::string>>{
             {"--max-failures", "-5"}, {"--connect-timeout", "nan"}, {"--connect-timeout", "-1"}}) {
        Child c({binary(), "run", casing, args[0], args[1]});
        c.close_input();
        c.lines();
        EXPECT_EQ(c.wait_exit(), 2) << args[0] << " " << args[1];
    }
}

TEST(CliEdges, FailNamingATaskThatCannotExistIsAnError) {
    for (const char* task : {"T4.nonsense", "T4.restore0.ask", "T4.restore1.nope", "T4.restore.ask",
                             "T1.restore1.ask", "T4.restore1", "T4.correct1.fix.restore1.x"}) {
        auto r = cli_run({"simulate", casing, "--fail", std::string(task) + "=restorable"});
        EXPECT_EQ(r.code, 2) << task;
        EXPECT_NE(r.err.find("--fail"), std::string::npos) << r.err;
    }
    EXPECT_EQ(cli_run({"simulate", casing, "--fail", "T4.correct2.fix=restorable", "--fail",
                       "T4=non_restorable"})
                  .code,
              0);
}

TEST(CliEdges, AnOutputThatCannotBeWrittenIsAnErrorWithExitTwo) {
    const std::string bad = "/nonexistent-dir/out";
    for (std::vector<std::string> args : std::vector<std::vector<std::string>>{
             {"schedule", casing, "--smt2", bad},
             {"schedule", casing, "--smt2", "/dev/full"},
             {"replay", casing, source_path("tests/replay/valid.trace"), "--smt2", "/dev/full"},
             {"export", casing, "-o", "/dev/full"},
             {"export", casing, "-o", bad},
             {"simulate", casing, "--gantt", "/dev/full"},
             {"check", casing, "--smt2", "/proc"}}) {
        auto r = cli_run(args);
        EXPECT_EQ(r.code, 2) << args[0] << " " << args[args.size() - 1] << ": " << r.err;
        EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.err;
    }
}

TEST(CliEdges, ReplayRefusesAScenarioLevelOutsideTheHumansRange) {
    auto trace = temp_path("level99.trace");
    std::ofstream(trace) << R"({"event":"scenario","present":["H","R"],"levels":{"H":99}})"
                         << "\n0 1 H T1\n";
    auto r = cli_run({"replay", casing, trace});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("level of H is 99, outside its levels 1..2"), std::string::npos) << r.err;
    std::ofstream(trace) << R"({"event":"scenario","present":["H","R"],"levels":{"H":4294967298}})"
                         << "\n";
    EXPECT_EQ(cli_run({"replay", casing, trace}).code, 1);
    fs::remove(trace);
}

TEST(CliEdges, ReplayJsonOnAMalformedTraceStillPrintsJson) {
    auto trace = temp_path("malformed.trace");
    std::ofstream(trace) << "0 1 H\n";
    auto r = cli_run({"replay", casing, trace, "--json"});
    EXPECT_EQ(r.code, 1);
    auto j = nlohmann::json::parse(r.out, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << r.out;
    EXPECT_EQ(j["valid"], false);
    ASSERT_EQ(j["errors"].size(), 1u);
    EXPECT_EQ(j["errors"][0]["line"], 1);
    EXPECT_EQ(
        j["errors"][0]["message"].get<std::string>().rfind("expected START END ACTOR TASK", 0), 0u);
    fs::remove(trace);
}

TEST(CliEdges, StandardOutputThatCannotBeWrittenIsAnErrorWithExitTwo) {
    pid_t pid = fork();
    if (pid == 0) {
        int full = ::open("/dev/full", O_WRONLY);
        dup2(full, 1);
        int null = ::open("/dev/null", O_WRONLY);
        dup2(null, 2);
        execl(binary().c_str(), binary().c_str(), "fmt", casing.c_str(),
              static_cast<char*>(nullptr));
        _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
}

TEST(CliEdges, OutOfMemoryIsAnInternalErrorWithExitThree) {
#ifdef HRCPLAN_UNDER_ASAN
    GTEST_SKIP() << "AddressSanitizer reserves more address space than the limit";
#else
    // a sparse 256 MiB file read under a 160 MiB address-space limit (the binary
    // itself needs about 48)
    auto big = temp_path("big.job");
    { std::ofstream(big) << "job \"x\"\n"; }
    fs::resize_file(big, 256u << 20);
    pid_t pid = fork();
    if (pid == 0) {
        rlimit limit{160u << 20, 160u << 20};
        setrlimit(RLIMIT_AS, &limit);
        int null = ::open("/dev/null", O_WRONLY);
        dup2(null, 1);
        dup2(null, 2);
        execl(binary().c_str(), binary().c_str(), "check", big.c_str(),
              static_cast<char*>(nullptr));
        _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    fs::remove(big);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 3);
#endif
}

// ------------------------------------------------------------------ the parser

TEST(ParserEdges, TwoHundredThousandRepeatedAttributesAreCappedAndFast) {
    std::string text = "job \"x\"\nactor H human\ntask A \"a\" by H";
    for (int i = 0; i < 200000; ++i)
        text += " final";
    text += "\n";
    auto begin = std::chrono::steady_clock::now();
    auto r = parse_job(text);
    std::string shown = render(r.diagnostics, "t.job", text);
    auto took = std::chrono::steady_clock::now() - begin;
    EXPECT_FALSE(r.job);
    EXPECT_LE(r.diagnostics.size(), 101u);
    ASSERT_FALSE(r.diagnostics.empty());
    EXPECT_EQ(r.diagnostics.items().back().code, "too-many-errors");
    EXPECT_LT(shown.size(), 200000u);
    EXPECT_LT(took, std::chrono::seconds(2 * slow)); // 92 s before the cap
}

TEST(ParserEdges, AByteOrderMarkIsAcceptedAndColumnsDoNotCountIt) {
    EXPECT_TRUE(parse_job("\xEF\xBB\xBFjob \"x\"\nactor H human\ntask A \"a\" by H final\n").job);
    auto r = parse_job("\xEF\xBB\xBFjob x\n");
    ASSERT_EQ(r.diagnostics.error_count(), 1u);
    EXPECT_EQ(r.diagnostics.items()[0].pos.column, 5u) << r.diagnostics.items()[0].message;
}

TEST(ParserEdges, ALevelThatIsNotAWholeNumberSaysSo) {
    for (const char* level : {"3.5", "1e308", "2x"}) {
        auto r = parse_job(
            std::string("job \"x\"\nactor H human levels 1..5\ntask A \"a\" by H level ") + level +
            " final\n");
        ASSERT_EQ(r.diagnostics.error_count(), 1u) << level;
        EXPECT_EQ(r.diagnostics.items()[0].message,
                  std::string("a level must be a whole number from 1 to 100, found '") + level +
                      "'");
        EXPECT_EQ(r.diagnostics.items()[0].pos.column, 23u);
    }
    auto r = parse_job("job \"x\"\nactor H human levels 1..2.5\ntask A \"a\" by H final\n");
    ASSERT_EQ(r.diagnostics.error_count(), 1u);
    EXPECT_NE(r.diagnostics.items()[0].message.find("levels must be a whole number"),
              std::string::npos);
}

TEST(ParserEdges, ADurationFinerThanAThousandthIsAnError) {
    auto r = parse_job("job \"x\"\nactor H human\ntask A \"a\" by H duration 0.0004 final\n");
    ASSERT_EQ(r.diagnostics.error_count(), 1u);
    EXPECT_EQ(
        r.diagnostics.items()[0].message,
        "duration 0.0004 is not a whole number of thousandths: durations have at most 3 decimals");
    EXPECT_EQ(r.diagnostics.items()[0].pos.line, 3u);
    EXPECT_EQ(r.diagnostics.items()[0].pos.column, 26u);
    EXPECT_TRUE(
        parse_job("job \"x\"\nactor H human\ntask A \"a\" by H duration 0.125000 final\n").job);
    auto e = parse_job("job \"x\"\nactor H human\ntask A \"a\" by H duration 1e3 final\n");
    ASSERT_EQ(e.diagnostics.error_count(), 1u);
    EXPECT_NE(e.diagnostics.items()[0].message.find("found '1e3'"), std::string::npos);
}

} // namespace
