// Faults at the edges, round two (issue 25): input nested as deep as a line
// allows, duplicate keys and NUL bytes in events, files replaced without ever
// being truncated, and the command line's silent choices made loud. Each test
// failed on main before its fix.
#include "cli_run.hpp"
#include "run_support.hpp"

#include "cli/commands.hpp"
#include "cli/driver.hpp"

#include <hrcplan/runtime/journal.hpp>
#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/spin.hpp>
#include <hrcplan/verify/verify_job.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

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

const std::string casing = source_path("models/casing-assembly.job");

std::string temp_path(const std::string& name) {
    return (fs::temp_directory_path() /
            ("hrcplan-faults-" + std::to_string(::getpid()) + "-" + name))
        .string();
}

std::string nested(std::size_t depth) {
    return std::string(depth, '[') + std::string(depth, ']');
}

struct InProcess {
    std::vector<nlohmann::json> out;
    cli::Driver driver{[this](const nlohmann::json& j) { out.push_back(j); }};
    std::ostringstream err;
    int rc = -1;
    explicit InProcess(const cli::DriverOptions& o) { rc = driver.open(o, err); }
    std::vector<nlohmann::json> feed(const std::string& line) {
        std::size_t from = out.size();
        driver.feed(line, ++number);
        return {out.begin() + static_cast<std::ptrdiff_t>(from), out.end()};
    }
    std::size_t number = 0;
};

cli::DriverOptions casing_options() {
    cli::DriverOptions o;
    o.file = casing;
    return o;
}

// The binary run with `input` on standard input and standard output and error
// captured, under a file size limit (RLIMIT_FSIZE) when `fsize_limit` is not 0.
struct Ran {
    int status = -1;
    std::string out, err;
    [[nodiscard]] bool exited() const { return WIFEXITED(status); }
    [[nodiscard]] int code() const { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }
};

std::string read_all(int fd) {
    std::string text;
    char buf[4096];
    for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) != 0;) {
        if (n < 0) {
            if (errno == EINTR)
                continue;
            break;
        }
        text.append(buf, static_cast<std::size_t>(n));
    }
    ::close(fd);
    return text;
}

// In a forked child: hrcplan (args[0]) with `args`; never returns.
[[noreturn]] void exec_args(const std::vector<std::string>& args) {
    std::vector<char*> argv;
    for (const auto& a : args)
        argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
}

// standard output and error are pipes (a file size limit does not apply to
// them); the outputs these tests make are far below a pipe's buffer
Ran spawn(const std::vector<std::string>& args, const std::string& input = "",
          rlim_t fsize_limit = 0, bool ignore_xfsz = false, rlim_t memory_limit = 0) {
    std::string in = temp_path("stdin");
    {
        std::ofstream f(in, std::ios::binary);
        f << input;
    }
    int out[2], err[2];
    EXPECT_EQ(pipe(out), 0);
    EXPECT_EQ(pipe(err), 0);
    pid_t pid = fork();
    if (pid == 0) {
        int i = ::open(in.c_str(), O_RDONLY);
        dup2(i, 0);
        dup2(out[1], 1);
        dup2(err[1], 2);
        close(out[0]);
        close(err[0]);
        if (ignore_xfsz)
            std::signal(SIGXFSZ, SIG_IGN);
        if (fsize_limit) {
            rlimit r{fsize_limit, fsize_limit};
            setrlimit(RLIMIT_FSIZE, &r);
        }
        if (memory_limit) {
            rlimit r{memory_limit, memory_limit};
            setrlimit(RLIMIT_AS, &r);
        }
        exec_args(args);
    }
    close(out[1]);
    close(err[1]);
    Ran r;
    r.out = read_all(out[0]);
    r.err = read_all(err[0]);
    waitpid(pid, &r.status, 0);
    fs::remove(in);
    return r;
}

// A fresh journal of the casing job with one event, T1 succeeded (the run that
// wrote it exit 0).
std::string journal_after_t1(const std::string& name) {
    const std::string journal = temp_path(name);
    fs::remove(journal);
    auto r = spawn({binary(), "run", casing, "--journal", journal},
                   "{\"event\":\"succeeded\",\"task\":\"T1\"}\n");
    EXPECT_EQ(r.code(), 0) << r.err;
    return journal;
}

// ------------------------------------------------------ 1. nesting depth

TEST(Faults, AnEventNestedOneHundredThousandDeepIsAnErrorLineNotACrash) {
    const std::string deep = nested(100000); // 200 KB, under the 1 MiB line limit
    Child c({binary(), "run", casing});
    c.send(R"({"event":"succeeded","task":)" + deep + "}");
    c.send(R"({"event":)" + deep + "}");
    c.send(R"({"event":"failed","task":"T1","kind":)" + deep + "}");
    c.send(R"({"event":"level_changed","human":"H","level":)" + deep + "}");
    c.send(R"({"event":"succeeded","task":"T1"})");
    c.close_input();
    auto lines = c.lines();
    EXPECT_EQ(c.wait_exit(), 0);
    ASSERT_EQ(lines.size(), 7u);
    for (std::size_t i = 2; i < 6; ++i) {
        auto e = nlohmann::json::parse(lines[i]);
        EXPECT_EQ(e["event"], "error") << lines[i];
        EXPECT_EQ(e["line"], i - 1);
        EXPECT_NE(e["message"].get<std::string>().find("nested deeper than 64"), std::string::npos)
            << lines[i];
        EXPECT_LT(lines[i].size(), 200u);
    }
    // the state unchanged: T1 still ran, and its success starts T2
    auto next = nlohmann::json::parse(lines[6]);
    EXPECT_EQ(next["event"], "start");
    EXPECT_EQ(next["task"], "T2");
}

TEST(Faults, AnErrorAboutADeepValueBuiltInMemoryQuotesOnlyItsStart) {
    // a library user may hand parse_event a value of any depth: the message is
    // made without serialising it (nlohmann's dump() recurses)
    nlohmann::json deep = nlohmann::json::array();
    nlohmann::json* at = &deep;
    for (int i = 0; i < 100000; ++i) {
        at->push_back(nlohmann::json::array());
        at = &(*at)[0];
    }
    nlohmann::json j{{"event", "succeeded"}};
    j["task"] = std::move(deep);
    auto e = cli::parse_event(j);
    ASSERT_FALSE(e.ok());
    EXPECT_EQ(e.error().message, "\"task\" must be a string, not " + std::string(60, '[') + "...");
}

TEST(Faults, AJournalWithAValidChainAndADeepHeaderValueIsRefusedNotACrash) {
    std::string journal = temp_path("deep.journal");
    std::uint32_t crc = 0;
    std::string line = runtime::journal_line(R"({"journal":)" + nested(100000) + "}", 0, crc);
    {
        std::ofstream f(journal, std::ios::binary);
        f << line << '\n';
    }
    Child c({binary(), "run", casing, "--journal", journal, "--resume"});
    c.close_input();
    auto lines = c.lines();
    EXPECT_EQ(c.wait_exit(), 1);
    EXPECT_TRUE(lines.empty());
    // and the reader in process says why, naming the line
    auto r = runtime::read_journal(parse_ok(slurp(casing)), "x", slurp(journal));
    EXPECT_EQ(r.error_line, 1u);
    EXPECT_NE(r.error.find("nested deeper than 64"), std::string::npos) << r.error;
    fs::remove(journal);
}

// ------------------------------------------------- 2. the event parser's gaps

TEST(Faults, ADuplicateKeyInAnEventIsAnErrorAndChangesNothing) {
    InProcess p(casing_options());
    ASSERT_EQ(p.rc, 0) << p.err.str();
    auto dup = p.feed(R"({"event":"succeeded","task":"T9","task":"T1"})");
    ASSERT_EQ(dup.size(), 1u);
    EXPECT_EQ(dup[0]["event"], "error") << dup[0].dump();
    EXPECT_NE(dup[0]["message"].get<std::string>().find("\"task\" appears twice"),
              std::string::npos)
        << dup[0].dump();
    auto again = p.feed(R"({"event":"succeeded","task":"T1","event":"succeeded"})");
    ASSERT_EQ(again.size(), 1u);
    EXPECT_EQ(again[0]["event"], "error");
    // T1 still runs: its success now starts T2
    auto ok = p.feed(R"({"event":"succeeded","task":"T1"})");
    ASSERT_FALSE(ok.empty());
    EXPECT_EQ(ok[0]["event"], "start");
    EXPECT_EQ(ok[0]["task"], "T2");
}

TEST(Faults, BytesAfterANulInALineMakeTheLineInvalid) {
    InProcess p(casing_options());
    ASSERT_EQ(p.rc, 0) << p.err.str();
    for (std::string tail : {std::string(), std::string("garbage"), std::string("}")}) {
        std::string line = R"({"event":"succeeded","task":"T1"})";
        line += '\0';
        line += tail;
        auto out = p.feed(line);
        ASSERT_EQ(out.size(), 1u) << tail;
        EXPECT_EQ(out[0]["event"], "error") << tail;
    }
    // and through the binary's line reader
    Child c({binary(), "run", casing});
    std::string line = R"({"event":"succeeded","task":"T1"})";
    line += '\0';
    line += "garbage";
    c.send(line);
    c.close_input();
    auto lines = c.lines();
    EXPECT_EQ(c.wait_exit(), 0);
    ASSERT_EQ(lines.size(), 3u);
    EXPECT_EQ(nlohmann::json::parse(lines[2])["event"], "error");
}

// -------------------------------------- 3. files replaced, never truncated

// a job of `tasks` tasks that is not in canonical form (blank lines between its lines)
std::string untidy_job(int tasks) {
    std::string text = chain_job(tasks, false), out;
    for (char ch : text) {
        out += ch;
        if (ch == '\n')
            out += "\n";
    }
    return out;
}

TEST(Faults, FmtInPlacePastTheFileSizeLimitLeavesTheJobFileIntact) {
    fs::path dir = temp_path("fmt-dir");
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::string job = (dir / "chain.job").string();
    const std::string text = untidy_job(600);
    ASSERT_GT(text.size(), 3 * 4096u);
    {
        std::ofstream f(job, std::ios::binary);
        f << text;
    }
    // SIGXFSZ ignored here, so that main's truncate-then-write shows as a short file
    auto r = spawn({binary(), "fmt", "-i", job}, "", 4096, true);
    EXPECT_EQ(r.code(), 2) << r.err;
    EXPECT_NE(r.err.find("cannot write " + job), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find(".chain.job."), std::string::npos) << "a temporary name: " << r.err;
    EXPECT_EQ(slurp(job), text) << "the job file was damaged";
    // nothing left behind in the directory
    std::size_t files = 0;
    for (const auto& e : fs::directory_iterator(dir))
        files += e.path().filename() != "chain.job";
    EXPECT_EQ(files, 0u);
    // and without the limit it is rewritten, keeping its permissions
    fs::permissions(job, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
    auto good = spawn({binary(), "fmt", "-i", job});
    EXPECT_EQ(good.code(), 0) << good.err;
    EXPECT_EQ(spawn({binary(), "fmt", "--check", job}).code(), 0);
    EXPECT_EQ(fs::status(job).permissions(),
              fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
    fs::remove_all(dir);
}

TEST(Faults, ExportAndVerifyOutputsPastTheFileSizeLimitKeepTheOldFile) {
    fs::path dir = temp_path("out-dir");
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::string pml = (dir / "casing.pml").string(), html = (dir / "casing.html").string();
    for (const auto& p : {pml, html}) {
        std::ofstream f(p, std::ios::binary);
        f << "the old file";
    }
    auto e = spawn({binary(), "export", casing, "-o", pml}, "", 1024, true);
    EXPECT_EQ(e.code(), 2) << e.err;
    EXPECT_EQ(slurp(pml), "the old file");
    auto v = spawn({binary(), "verify", casing, "--engine", "explore", "--max-failures", "0",
                    "--no-progress", "--html", html},
                   "", 1024, true);
    EXPECT_EQ(v.code(), 2) << v.err;
    EXPECT_NE(v.err.find("cannot write " + html), std::string::npos) << v.err;
    EXPECT_EQ(slurp(html), "the old file");
    std::size_t files = 0;
    for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir))
        ++files;
    EXPECT_EQ(files, 2u);
    fs::remove_all(dir);
}

// ---------------------------------------- 4. ulimit -f and the journal

std::string casing_input_with_ids() {
    std::string input;
    int n = 0;
    for (const auto& e : casing_events()) {
        auto j = nlohmann::json::parse(e);
        j["id"] = "e" + std::to_string(++n);
        input += j.dump() + "\n";
    }
    return input;
}

TEST(Faults, AJournalPastTheFileSizeLimitIsAnErrorNamingTheFileAndTheEventNotASignal) {
    std::string journal = temp_path("fsize.journal");
    fs::remove(journal);
    // room for the header and a few events, not for the whole run
    auto r = spawn({binary(), "run", casing, "--journal", journal}, casing_input_with_ids(), 600);
    EXPECT_TRUE(r.exited()) << "killed by signal " << WTERMSIG(r.status);
    EXPECT_EQ(r.code(), 2) << r.err;
    EXPECT_NE(r.err.find("cannot write " + journal), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(", id \"e"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("\"event\":\"error\""), std::string::npos) << r.out;
    fs::remove(journal);
    // and a header that cannot be written at all
    auto h = spawn({binary(), "run", casing, "--journal", journal}, casing_input_with_ids(), 64);
    EXPECT_TRUE(h.exited()) << "killed by signal " << WTERMSIG(h.status);
    EXPECT_EQ(h.code(), 2) << h.err;
    EXPECT_NE(h.err.find("cannot write " + journal), std::string::npos) << h.err;
    fs::remove(journal);
}

// ------------------------------------------------------ 5. silent choices

TEST(Faults, ResumeWithAnotherFailureBoundIsAUsageErrorLikeAnotherLevel) {
    std::string journal = temp_path("bound.journal");
    fs::remove(journal);
    auto first = spawn({binary(), "run", casing, "--journal", journal},
                       R"({"event":"succeeded","task":"T1"})"
                       "\n");
    ASSERT_EQ(first.code(), 0) << first.err;
    auto other =
        spawn({binary(), "run", casing, "--journal", journal, "--resume", "--max-failures", "0"});
    EXPECT_EQ(other.code(), 2) << other.err;
    EXPECT_NE(other.err.find("--max-failures 16"), std::string::npos) << other.err;
    // the journal's own bound, or none, goes on
    EXPECT_EQ(
        spawn({binary(), "run", casing, "--journal", journal, "--resume", "--max-failures", "16"})
            .code(),
        0);
    EXPECT_EQ(spawn({binary(), "run", casing, "--journal", journal, "--resume"}).code(), 0);
    fs::remove(journal);
}

TEST(Faults, AnEmptyPathIsRefusedNotTakenAsNone) {
    auto run = spawn({binary(), "run", casing, "--journal", ""});
    EXPECT_EQ(run.code(), 2) << run.err;
    EXPECT_NE(run.err.find("empty path"), std::string::npos) << run.err;
    auto verify = cli_run({"verify", casing, "--engine", "explore", "--max-failures", "0",
                           "--no-progress", "--work-dir", ""});
    EXPECT_EQ(verify.code, 2) << verify.err;
    auto html = cli_run({"verify", casing, "--engine", "explore", "--max-failures", "0",
                         "--no-progress", "--html", ""});
    EXPECT_EQ(html.code, 2) << html.err;
    auto exported = cli_run({"export", casing, "-o", ""});
    EXPECT_EQ(exported.code, 2) << exported.err;
    EXPECT_TRUE(exported.out.empty());
}

TEST(Faults, ALevelGivenTwiceForTheSameHumanIsAUsageError) {
    auto twice = cli_run({"simulate", casing, "--level", "H=1", "--level", "H=2"});
    EXPECT_EQ(twice.code, 2) << twice.err;
    EXPECT_NE(twice.err.find("already given"), std::string::npos) << twice.err;
    EXPECT_TRUE(twice.out.empty());
    EXPECT_EQ(cli_run({"simulate", casing, "--level", "1", "--level", "2"}).code, 2);
    // one level per human is still fine
    EXPECT_EQ(cli_run({"simulate", casing, "--level", "H=1"}).code, 0);
}

TEST(Faults, NumbersOfFlagsAreDecimalOnly) {
    for (const char* text : {"0x10", "0b1", "0o7", "+3", " 3", "3 "}) {
        auto verify = cli_run(
            {"verify", casing, "--engine", "explore", "--no-progress", "--max-failures", text});
        EXPECT_EQ(verify.code, 2) << text << ": " << verify.err;
        auto exported = cli_run({"export", casing, "--max-failures", text});
        EXPECT_EQ(exported.code, 2) << text << ": " << exported.err;
        EXPECT_TRUE(exported.out.empty()) << text;
    }
    auto run = spawn({binary(), "run", casing, "--max-failures", "0x10"});
    EXPECT_EQ(run.code(), 2) << run.err;
    EXPECT_NE(run.err.find("decimal"), std::string::npos) << run.err;
    EXPECT_EQ(cli_run({"export", casing, "--max-failures", "3"}).code, 0);
}

TEST(Faults, AnEndlessInputFileIsRefusedPastSixtyFourMebibytes) {
    // a memory limit, so that the unbounded read of main ends (as out of memory)
    // instead of taking the machine's memory; the sanitizers' build needs its own
#ifdef HRCPLAN_UNDER_ASAN
    const rlim_t memory = 0;
#else
    const rlim_t memory = rlim_t{1} << 30;
#endif
    auto r = spawn({binary(), "check", "/dev/zero"}, "", 0, false, memory);
    EXPECT_EQ(r.code(), 2) << r.err;
    EXPECT_NE(r.err.find("cannot read /dev/zero"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("64 MiB"), std::string::npos) << r.err;
}

// ------------------------------------------- 6. scenario counts past 2^64

TEST(Faults, CheckCountsScenariosPastTwoToTheSixtyFourWithoutWrappingOrSaturating) {
    std::string text = "job \"many\"\nactor R robot\n";
    for (int i = 0; i < 1000; ++i)
        text += "actor H" + std::to_string(i) + " human optional\n";
    text += "task T \"t\" by R final\n";
    std::string job = temp_path("many.job");
    {
        std::ofstream f(job);
        f << text;
    }
    auto r = cli_run({"check", job});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out.find("18446744073709551615"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("more than 2^64 scenarios (a number of 302 digits)"), std::string::npos)
        << r.out;
    // exactly, when it fits
    std::string small = "job \"few\"\nactor R robot\n";
    for (int i = 0; i < 64; ++i)
        small += "actor H" + std::to_string(i) + " human optional\n";
    small += "task T \"t\" by R final\n";
    {
        std::ofstream f(job);
        f << small;
    }
    auto exact = cli_run({"check", job});
    EXPECT_EQ(exact.code, 0) << exact.err;
    EXPECT_NE(exact.out.find("18446744073709551616 scenarios"), std::string::npos) << exact.out;
    fs::remove(job);
}

// ---------------------------------------------------- 7. --topic-prefix

TEST(Faults, ATopicPrefixNoBrokerTakesIsAUsageErrorBeforeConnecting) {
    for (const std::string& prefix :
         {std::string("cell\xff\xfe"), std::string(70000, 'a'), std::string("a/+/b"),
          std::string("cell\x01"), std::string("$SYS/cell")}) {
        // no broker on port 1: main tried to connect (exit 1), or served nothing for ever
        auto r = spawn({binary(), "run", casing, "--mqtt", "127.0.0.1:1", "--connect-timeout", "1",
                        "--topic-prefix", prefix});
        EXPECT_EQ(r.code(), 2) << prefix.substr(0, 20) << ": " << r.err.substr(0, 300);
        EXPECT_NE(r.err.find("--topic-prefix"), std::string::npos) << r.err.substr(0, 300);
        EXPECT_LT(r.err.size(), 400u);
    }
}

// ------------------------------------------ 8. SPIN stopped by a signal

// the processes whose working directory is under `dir`
std::vector<pid_t> working_under(const fs::path& dir) {
    std::vector<pid_t> found;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/proc", ec)) {
        const std::string name = e.path().filename().string();
        if (name.find_first_not_of("0123456789") != std::string::npos)
            continue;
        auto cwd = fs::read_symlink(e.path() / "cwd", ec);
        if (!ec && cwd.string().rfind(dir.string(), 0) == 0)
            found.push_back(std::stoi(name));
    }
    return found;
}

TEST(Faults, VerifyWithSpinStoppedBySigtermLeavesNoCompilerAndNoDirectory) {
    if (auto why = verify::spin_missing())
        GTEST_SKIP() << *why;
    for (int sig : {SIGTERM, SIGINT}) {
        fs::path tmp = temp_path("spin-tmp-" + std::to_string(sig));
        fs::remove_all(tmp);
        fs::create_directories(tmp);
        pid_t pid = fork();
        if (pid == 0) {
            int null = ::open("/dev/null", O_RDWR);
            dup2(null, 0);
            dup2(null, 1);
            dup2(null, 2);
            ::setenv("TMPDIR", tmp.c_str(), 1);
            execl(binary().c_str(), binary().c_str(), "verify", casing.c_str(), "--engine", "spin",
                  "--no-progress", static_cast<char*>(nullptr));
            _exit(127);
        }
        // wait until SPIN or cc runs in its directory (or verify ended first)
        int status = 0;
        bool ended = false;
        while (working_under(tmp).empty()) {
            if (waitpid(pid, &status, WNOHANG) == pid) {
                ended = true;
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        ASSERT_FALSE(ended) << "verify ended before it ran anything";
        ::kill(pid, sig);
        ASSERT_EQ(waitpid(pid, &status, 0), pid);
        EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << status;
        // what it started was killed (the kernel may take a moment to reap it)
        for (int i = 0; i < 1000 && !working_under(tmp).empty(); ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        EXPECT_TRUE(working_under(tmp).empty()) << "cc or pan outlived hrcplan";
        EXPECT_TRUE(fs::is_empty(tmp)) << "the temporary directory was left behind";
        fs::remove_all(tmp);
    }
}

// --------------------------------------- 11. pictures past Graphviz's limits

TEST(Faults, AnSvgBeyondGraphvizsLimitsIsExitTwoNamingTheLimitAndNoTemporaryFile) {
    std::string job = temp_path("wide.job");
    {
        std::ofstream f(job);
        f << "job \"wide\"\nactor H human\ntask T1 \"" << std::string(17000, 'x')
          << "\" by H\ntask T2 \"t\" by H after T1 final\n";
    }
    ASSERT_EQ(cli_run({"check", job}).code, 0);
    std::string svg = temp_path("wide.svg");
    auto r = cli_run({"export", job, "--format", "svg", "-o", svg});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("16384"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("hrcplan-dot"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("graph.dot"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(svg));
    fs::remove(job);
}

// ------------------------------------------- round three (issue 25's third campaign)

// `export a.job -o a.job` replaced the job with Promela (exit 0), `schedule a.job
// --smt2 a.job` with SMT-LIB: an output that is an input is refused, by name or
// by any other name of the same file, and the input is kept.
TEST(Faults, AnOutputThatIsTheCommandsInputIsRefusedAndTheInputKept) {
    const std::string job = temp_path("same.job"), alias = temp_path("alias.job");
    fs::copy_file(casing, job, fs::copy_options::overwrite_existing);
    fs::remove(alias);
    fs::create_symlink(job, alias);
    const std::string before = slurp(job);
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"export", job, "--format", "promela", "-o", job},
          std::vector<std::string>{"export", job, "--format", "promela", "-o", alias},
          std::vector<std::string>{"schedule", job, "--smt2", alias}}) {
        auto r = cli_run(args);
        EXPECT_EQ(r.code, 2) << args[0] << ": " << r.out << r.err;
        EXPECT_NE(r.err.find("it is an input of this command"), std::string::npos) << r.err;
        EXPECT_EQ(slurp(job), before) << args[0];
    }
    // fmt -i is the one command that replaces its input, as it says
    std::ofstream(job, std::ios::app) << "\n\n";
    auto r = cli_run({"fmt", "-i", job});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(slurp(job), before);
    fs::remove(alias);
    fs::remove(job);
}

// As root every file is writable: a 0444 output was replaced (exit 0). A file
// without any write permission is refused for root too, and kept.
TEST(Faults, AFileWithoutWritePermissionIsRefusedForRootToo) {
    const std::string out = temp_path("ro.pml");
    std::ofstream(out) << "keep\n";
    fs::permissions(out, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
    auto r = cli_run({"export", casing, "--format", "promela", "-o", out});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("Permission denied"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(out), "keep\n");
    fs::permissions(out, fs::perms::owner_all);
    fs::remove(out);
}

// A dangling link was replaced by a file (the link lost, its target never made);
// a loop of links was replaced too. The link is followed, its target made; a loop
// is refused.
TEST(Faults, ADanglingLinkIsFollowedAndALoopOfLinksRefused) {
    const std::string link = temp_path("dangling.pml"), target = temp_path("target.pml"),
                      loop = temp_path("loop.pml");
    fs::remove(link);
    fs::remove(target);
    fs::remove(loop);
    fs::create_symlink(target, link);
    auto r = cli_run({"export", casing, "--format", "promela", "-o", link});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_symlink(link));
    EXPECT_TRUE(fs::is_regular_file(target));
    EXPECT_NE(slurp(target).find("proctype"), std::string::npos);
    fs::create_symlink(loop, loop);
    r = cli_run({"export", casing, "--format", "promela", "-o", loop});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("symbolic links"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::is_symlink(loop));
    for (const auto& p : {link, target, loop})
        fs::remove(p);
}

// `fmt -i` on a FIFO read it, then waited for ever for a reader; `-o` a FIFO
// nobody reads waited too. Both are refused at once.
TEST(Faults, AFifoIsNotRewrittenInPlaceAndOneNobodyReadsIsNotWaitedOn) {
    const std::string fifo = temp_path("fifo.pml");
    fs::remove(fifo);
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    auto r = spawn({binary(), "export", casing, "--format", "promela", "-o", fifo});
    EXPECT_EQ(r.code(), 2) << r.err;
    EXPECT_NE(r.err.find("a FIFO that nobody reads"), std::string::npos) << r.err;
    r = spawn({binary(), "fmt", "-i", fifo});
    EXPECT_EQ(r.code(), 2) << r.err;
    EXPECT_NE(r.err.find("not a regular file"), std::string::npos) << r.err;
    fs::remove(fifo);
}

// A reader that goes away killed every command with SIGPIPE (exit 141), `run`
// included, without a word. It is exit 2, said, as for /dev/full.
TEST(Faults, AReaderThatGoesAwayIsExitTwoNotSigpipe) {
    const std::string big = temp_path("chain.job");
    {
        std::ofstream f(big);
        f << "job \"chain\"\nactor H human\ntask T0 \"t\" by H\n";
        for (int i = 1; i <= 3000; ++i)
            f << "task T" << i << " \"t\" by H after T" << i - 1 << "\n";
        f << "task F \"f\" by H after T3000 final\n";
    }
    std::string events;
    for (int i = 0; i <= 3000; ++i)
        events += "{\"event\":\"succeeded\",\"task\":\"T" + std::to_string(i) + "\"}\n";
    const std::string in = temp_path("events");
    std::ofstream(in) << events;
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{binary(), "fmt", big},
          std::vector<std::string>{binary(), "simulate", big},
          std::vector<std::string>{binary(), "run", big}}) {
        int out[2], err[2];
        ASSERT_EQ(pipe(out), 0);
        ASSERT_EQ(pipe(err), 0);
        pid_t pid = fork();
        if (pid == 0) {
            int i = ::open(in.c_str(), O_RDONLY);
            dup2(i, 0);
            dup2(out[1], 1);
            dup2(err[1], 2);
            close(out[0]);
            close(err[0]);
            std::vector<char*> argv;
            for (const auto& a : args)
                argv.push_back(const_cast<char*>(a.c_str()));
            argv.push_back(nullptr);
            execv(argv[0], argv.data());
            _exit(127);
        }
        close(out[1]);
        close(err[1]);
        char one;
        EXPECT_EQ(::read(out[0], &one, 1), 1);
        close(out[0]); // the reader goes away after one byte
        std::string said = read_all(err[0]);
        int status = 0;
        waitpid(pid, &status, 0);
        ASSERT_TRUE(WIFEXITED(status))
            << args[1] << ": signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
        EXPECT_EQ(WEXITSTATUS(status), 2) << args[1] << ": " << said;
        EXPECT_NE(said.find("cannot write standard output"), std::string::npos) << said;
    }
    fs::remove(in);
    fs::remove(big);
}

// A client id MQTT refuses (a control character, not UTF-8, too long, or a job
// name too long for the will) failed with exit 1 and no word. Usage errors, said,
// before any connection (no broker on port 1).
TEST(Faults, AClientIdMqttRefusesIsAUsageErrorSaidBeforeConnecting) {
    for (const std::string& id : {std::string("cell\x01"), std::string("cell\xff\xfe"),
                                  std::string(65536, 'c'), std::string()}) {
        auto r = spawn({binary(), "run", casing, "--mqtt", "127.0.0.1:1", "--connect-timeout", "1",
                        "--client-id", id});
        EXPECT_EQ(r.code(), 2) << r.err.substr(0, 300);
        EXPECT_NE(r.err.find("client id"), std::string::npos) << r.err.substr(0, 300);
        EXPECT_LT(r.err.size(), 400u);
    }
    const std::string job = temp_path("long-name.job");
    std::ofstream(job) << "job \"" << std::string(66000, 'j')
                       << "\"\nactor H human\ntask A \"a\" by H final\n";
    auto r = spawn({binary(), "run", job, "--mqtt", "127.0.0.1:1", "--connect-timeout", "1",
                    "--topic-prefix", "lp"});
    EXPECT_EQ(r.code(), 2) << r.err.substr(0, 300);
    EXPECT_NE(r.err.find("will messages have at most 65535"), std::string::npos)
        << r.err.substr(0, 300);
    fs::remove(job);
}

// No broker was exit 1, the code of findings: it is an input that cannot be read.
TEST(Faults, NoBrokerToReachIsExitTwo) {
    auto r = spawn({binary(), "run", casing, "--mqtt", "127.0.0.1:1", "--connect-timeout", "1"});
    EXPECT_EQ(r.code(), 2) << r.err;
    EXPECT_NE(r.err.find("no MQTT broker at 127.0.0.1:1"), std::string::npos) << r.err;
}

// --max-memory read `0x10`, ` 3` and `16` as a few bytes (every search stopped at
// once, "incomplete") and an empty value as none; schedule --timeout took `0x10`.
TEST(Faults, SizesAndTimeoutsAreDecimalAndSizesHaveAUnit) {
    for (const std::string& v : {std::string(""), std::string("0x10"), std::string(" 3"),
                                 std::string("16"), std::string("1.5"), std::string("-2G")}) {
        auto r = cli_run({"verify", casing, "--engine", "explore", "--max-memory", v});
        EXPECT_EQ(r.code, 2) << "'" << v << "': " << r.err;
        EXPECT_NE(r.err.find("--max-memory"), std::string::npos) << r.err;
    }
    auto ok = cli_run({"verify", source_path("models/figure-1.job"), "--engine", "explore",
                       "--max-memory", "512M"});
    EXPECT_NE(ok.code, 2) << ok.err;
    for (const std::string& v : {std::string(""), std::string("0x10"), std::string("-1")}) {
        auto r = cli_run({"schedule", casing, "--timeout", v});
        EXPECT_EQ(r.code, 2) << "'" << v << "': " << r.err;
    }
    // a --work-dir that cannot be a directory is exit 2 before any search
    const std::string file = temp_path("workdir-file");
    std::ofstream(file) << "x";
    auto wd = cli_run({"verify", casing, "--engine", "spin", "--work-dir", file});
    EXPECT_EQ(wd.code, 2) << wd.out << wd.err;
    EXPECT_NE(wd.err.find("--work-dir"), std::string::npos) << wd.err;
    fs::remove(file);
}

// A resume of a journal that ended blocked said only `resumed` (exit 1 without
// the reason). It says `blocked` again, as a finished one says `finished`.
TEST(Faults, AResumedBlockedRunSaysBlockedAgain) {
    const std::string journal = temp_path("blocked.journal");
    fs::remove(journal);
    auto first = spawn({binary(), "run", casing, "--journal", journal},
                       "{\"event\":\"succeeded\",\"task\":\"T1\"}\n"
                       "{\"event\":\"actor_lost\",\"actor\":\"H\"}\n");
    EXPECT_EQ(first.code(), 1) << first.err;
    EXPECT_NE(first.out.find("\"event\":\"blocked\""), std::string::npos) << first.out;
    auto again = spawn({binary(), "run", casing, "--journal", journal, "--resume"});
    EXPECT_EQ(again.code(), 1) << again.err;
    EXPECT_NE(again.out.find("\"event\":\"resumed\""), std::string::npos) << again.out;
    EXPECT_NE(again.out.find("\"event\":\"blocked\""), std::string::npos) << again.out;
    fs::remove(journal);
}

// The re-check of round three. With standard output (or error) closed, the
// journal took descriptor 1 (or 2) and the run's output lines (or diagnostics)
// were written into it: the next resume found it damaged.
TEST(Faults, AClosedStandardOutputOrErrorNeverLandsInTheJournal) {
    for (int closed : {1, 2}) {
        const std::string journal = temp_path("closed-" + std::to_string(closed) + ".journal");
        const std::string in = temp_path("closed-events");
        fs::remove(journal);
        std::ofstream(in) << "{\"event\":\"succeeded\",\"task\":\"T1\",\"id\":1}\n"
                             "{\"event\":\"succeeded\",\"task\":\"T2\",\"id\":2}\n";
        pid_t pid = fork();
        if (pid == 0) {
            int i = ::open(in.c_str(), O_RDONLY);
            dup2(i, 0);
            int null = ::open("/dev/null", O_WRONLY);
            dup2(null, closed == 1 ? 2 : 1);
            ::close(closed);
            execl(binary().c_str(), binary().c_str(), "run", casing.c_str(), "--journal",
                  journal.c_str(), static_cast<char*>(nullptr));
            _exit(127);
        }
        int status = 0;
        waitpid(pid, &status, 0);
        ASSERT_TRUE(WIFEXITED(status));
        // every line of the journal is a journal line, and it resumes
        std::ifstream f(journal);
        int lines = 0;
        for (std::string line; std::getline(f, line); ++lines)
            EXPECT_NE(line.find("\"crc\""), std::string::npos) << closed << ": " << line;
        EXPECT_GE(lines, 2) << closed;
        auto again = spawn({binary(), "run", casing, "--journal", journal, "--resume"});
        EXPECT_EQ(again.code(), 0) << closed << ": " << again.err;
        fs::remove(journal);
        fs::remove(in);
    }
}

// `--journal /dev/stdout > out.txt`: the journal's lines and the outputs in one
// file, the journal lost. Refused.
TEST(Faults, AJournalThatIsStandardOutputIsRefused) {
    auto r = spawn({binary(), "run", casing, "--journal", "/dev/stdout"}, "");
    // standard output is a pipe here: not a regular file
    EXPECT_EQ(r.code(), 2) << r.err;
    const std::string out = temp_path("journal-out.txt");
    pid_t pid = fork();
    if (pid == 0) {
        int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(o, 1);
        int null = ::open("/dev/null", O_RDWR);
        dup2(null, 0);
        dup2(null, 2);
        execl(binary().c_str(), binary().c_str(), "run", casing.c_str(), "--journal", "/dev/stdout",
              static_cast<char*>(nullptr));
        _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    fs::remove(out);
}

// `/dev/stdout` into a pipe: its /proc link names no file, and the output was
// refused (`No such file or directory`). It is written directly.
TEST(Faults, DevStdoutIntoAPipeIsWrittenDirectly) {
    auto r = spawn({binary(), "export", casing, "--format", "promela", "-o", "/dev/stdout"});
    EXPECT_EQ(r.code(), 0) << r.err;
    EXPECT_NE(r.out.find("proctype"), std::string::npos);
}

// `export - -o a.job < a.job` replaced the job: a file redirected to standard
// input is an input too. And `check a.job b.job --smt2 .` wrote a.job's query
// over b.job before reading it: every FILE named is an input from the start.
TEST(Faults, InputsOnStandardInputOrNamedLaterAreNeverReplaced) {
    const std::string job = temp_path("stdin-in.job");
    fs::copy_file(casing, job, fs::copy_options::overwrite_existing);
    const std::string before = slurp(job);
    pid_t pid = fork();
    if (pid == 0) {
        int i = ::open(job.c_str(), O_RDONLY);
        dup2(i, 0);
        int null = ::open("/dev/null", O_WRONLY);
        dup2(null, 1);
        dup2(null, 2);
        execl(binary().c_str(), binary().c_str(), "export", "-", "--format", "promela", "-o",
              job.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    EXPECT_EQ(slurp(job), before);
    fs::remove(job);
    const fs::path dir = temp_path("multi");
    fs::remove_all(dir);
    fs::create_directories(dir);
    fs::copy_file(casing, dir / "a.job");
    fs::copy_file(casing, dir / "a.scenario1.smt2"); // a job file, by its name a query
    auto r = cli_run({"check", (dir / "a.job").string(), (dir / "a.scenario1.smt2").string(),
                      "--smt2", dir.string()});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(slurp((dir / "a.scenario1.smt2").string()), before);
    fs::remove_all(dir);
}

// The final re-check. `run --journal notes.txt --resume` took a one-line file
// without a newline (a one-line job, notes) for a journal cut in its first line,
// and replaced it with a header. A torn line must begin as a journal line does.
TEST(Faults, AOneLineFileWithoutANewlineIsNotTakenForATornJournal) {
    const std::string notes = temp_path("notes.txt");
    std::ofstream(notes) << "precious data, no newline";
    auto r = spawn({binary(), "run", casing, "--journal", notes, "--resume"});
    EXPECT_EQ(r.code(), 1) << r.err;
    EXPECT_NE(r.err.find("not a journal"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(notes), "precious data, no newline");
    fs::remove(notes);
    // a journal cut inside its first line is still one
    const std::string cut = temp_path("cut.journal");
    std::ofstream(cut) << "{\"jo";
    r = spawn({binary(), "run", casing, "--journal", cut, "--resume"});
    EXPECT_EQ(r.code(), 0) << r.err;
    fs::remove(cut);
}

// `export -o J` replaced the journal a running cell held (locked): the events it
// accepted afterwards went to a file no name reaches. A locked file is refused.
TEST(Faults, AFileARunHoldsIsNeverReplacedUnderIt) {
    const std::string journal = temp_path("held.journal");
    fs::remove(journal);
    int in[2];
    ASSERT_EQ(pipe(in), 0);
    pid_t pid = fork();
    if (pid == 0) {
        dup2(in[0], 0);
        ::close(in[1]);
        int null = ::open("/dev/null", O_WRONLY);
        dup2(null, 1);
        dup2(null, 2);
        execl(binary().c_str(), binary().c_str(), "run", casing.c_str(), "--journal",
              journal.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    ::close(in[0]);
    // the run holds its journal once the header is there
    for (int i = 0; i < 200 && (!fs::exists(journal) || fs::file_size(journal) == 0); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    auto r = cli_run({"export", casing, "--format", "dot", "-o", journal});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("holds it locked"), std::string::npos) << r.err;
    ::close(in[1]);
    int status = 0;
    waitpid(pid, &status, 0);
    auto again = spawn({binary(), "run", casing, "--journal", journal, "--resume"});
    EXPECT_EQ(again.code(), 0) << again.err;
    fs::remove(journal);
}

// `fmt -i /proc/self/fd/3` of a deleted file, or `-o /dev/stdout >> log`: the
// /proc link's text named another file (`v.job (deleted)`), or the log was
// replaced. A /proc link is written through, appended, never renamed over.
TEST(Faults, AProcLinkIsWrittenThroughItsDescriptorNeverReplacedByName) {
    const std::string log = temp_path("append.log");
    std::ofstream(log) << "first line\n";
    pid_t pid = fork();
    if (pid == 0) {
        int fd = ::open(log.c_str(), O_WRONLY | O_APPEND);
        dup2(fd, 1);
        execl(binary().c_str(), binary().c_str(), "export", casing.c_str(), "--format", "dot", "-o",
              "/dev/stdout", static_cast<char*>(nullptr));
        _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
    const std::string text = slurp(log);
    EXPECT_EQ(text.rfind("first line\n", 0), 0u) << text.substr(0, 40);
    EXPECT_NE(text.find("digraph"), std::string::npos);
    fs::remove(log);
}

// ------------------------------------------------------ the last items, round four

// The child's standard descriptors set by `setup`, then hrcplan run with `args`:
// its exit status (as waitpid gives it).
template <class Setup> int spawn_with(const std::vector<std::string>& args, Setup setup) {
    pid_t pid = fork();
    if (pid == 0) {
        setup();
        exec_args(args);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    return status;
}

void quiet_stderr() {
    int null = ::open("/dev/null", O_WRONLY);
    dup2(null, 2);
}

// `fmt a.job 1<>a.job` wrote the formatted job over itself from byte 0 (a longer
// text, or a shorter one with the old tail left), and `check b.job >> b.job`
// appended its summary to the job. Standard output on an input is refused.
TEST(Faults, StandardOutputOpenedOnAnInputIsRefusedAndTheInputKept) {
    const std::string job = temp_path("stdout-in.job");
    std::ofstream(job) << "job \"x\"   \nactor H human\ntask A \"a\" by H final\n";
    const std::string before = slurp(job);
    for (int flags : {O_RDWR, O_WRONLY | O_APPEND}) {
        for (const char* command : {"fmt", "check"}) {
            int status = spawn_with({binary(), command, job}, [&] {
                int fd = ::open(job.c_str(), flags);
                dup2(fd, 1);
                quiet_stderr();
            });
            ASSERT_TRUE(WIFEXITED(status));
            EXPECT_EQ(WEXITSTATUS(status), 2) << command << " flags " << flags;
            EXPECT_EQ(slurp(job), before) << command << " flags " << flags;
        }
    }
    // another file as standard output is fine
    const std::string other = temp_path("stdout-other.txt");
    int status = spawn_with({binary(), "fmt", job}, [&] {
        int fd = ::open(other.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, 1);
    });
    EXPECT_EQ(WEXITSTATUS(status), 0);
    EXPECT_NE(slurp(other).find("task A"), std::string::npos);
    fs::remove(job);
    fs::remove(other);
}

// `check - < somedir` read a directory as an empty job (exit 1, "no job"): a read
// error of standard input is one (exit 2, the reason).
TEST(Faults, AReadErrorOnStandardInputIsExitTwoNotAnEmptyJob) {
    const std::string err = temp_path("stdin-dir.err");
    int status = spawn_with({binary(), "check", "-"}, [&] {
        int dir = ::open("/", O_RDONLY | O_DIRECTORY);
        dup2(dir, 0);
        int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(e, 2);
        int null = ::open("/dev/null", O_WRONLY);
        dup2(null, 1);
    });
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    EXPECT_NE(slurp(err).find("cannot read <stdin>: Is a directory"), std::string::npos)
        << slurp(err);
    fs::remove(err);
}

// SIGTERM while `fmt -i` wrote its temporary file left `.a.job.hrcplan-XXXXXX`
// behind. A signal that ends hrcplan then removes it first, and the job is whole.
TEST(Faults, ASignalDuringAReplacementLeavesNoTemporaryFileAndTheJobWhole) {
    const fs::path dir = temp_path("signalled");
    fs::remove_all(dir);
    fs::create_directories(dir);
    // a job large enough that its temporary file is seen being written
    std::string text = "job \"big\"\nactor H human\n";
    const int n = 40000;
    for (int i = 0; i < n; ++i)
        text += "task T" + std::to_string(i) + " \"task " + std::to_string(i) +
                " with a description long enough to make a large file\"   by H" +
                (i ? " after T" + std::to_string(i - 1) : std::string()) +
                (i == n - 1 ? " final" : "") + "\n";
    const std::string job = (dir / "a.job").string();
    int caught = 0;
    for (int trial = 0; trial < 8 && caught < 2; ++trial) {
        std::ofstream(job, std::ios::binary | std::ios::trunc) << text;
        pid_t pid = fork();
        if (pid == 0) {
            quiet_stderr();
            execl(binary().c_str(), binary().c_str(), "fmt", "-i", job.c_str(),
                  static_cast<char*>(nullptr));
            _exit(127);
        }
        bool seen = false;
        int status = 0;
        while (!seen && waitpid(pid, &status, WNOHANG) == 0) {
            for (const auto& e : fs::directory_iterator(dir))
                if (e.path().filename().string().rfind(".a.job.hrcplan-", 0) == 0)
                    seen = true;
            if (seen)
                ::kill(pid, SIGTERM);
        }
        if (seen) {
            waitpid(pid, &status, 0);
            ++caught;
        }
        std::vector<std::string> left;
        for (const auto& e : fs::directory_iterator(dir))
            if (e.path().filename() != "a.job")
                left.push_back(e.path().filename().string());
        EXPECT_TRUE(left.empty()) << "left behind: " << left.front();
        // the job is the old text or the formatted one, whole
        auto r = cli_run({"check", job});
        EXPECT_EQ(r.code, 0) << r.err.substr(0, 200);
    }
    EXPECT_GT(caught, 0) << "no run was signalled while it wrote";
    fs::remove_all(dir);
}

// As root, `fmt -i` made the job root's (the temporary file's owner): a job in an
// operator's directory became one they could no longer edit.
TEST(Faults, ReplacingAFileKeepsItsOwnerAndGroup) {
    if (::geteuid() != 0)
        GTEST_SKIP() << "only root may give a file to another owner";
    const std::string job = temp_path("owned.job");
    std::ofstream(job) << "job \"x\"   \nactor H human\ntask A \"a\" by H final\n";
    ASSERT_EQ(::chown(job.c_str(), 4321, 4322), 0);
    ASSERT_EQ(::chmod(job.c_str(), 0640), 0);
    auto r = cli_run({"fmt", "-i", job});
    EXPECT_EQ(r.code, 0) << r.err;
    struct stat st {};
    ASSERT_EQ(::stat(job.c_str(), &st), 0);
    EXPECT_EQ(st.st_uid, 4321u);
    EXPECT_EQ(st.st_gid, 4322u);
    EXPECT_EQ(st.st_mode & 07777, 0640u);
    fs::remove(job);
}

// `-o /dev/tty` without a terminal was refused as "a FIFO that nobody reads".
TEST(Faults, ADeviceThatIsNotThereIsNotCalledAFifo) {
    const std::string err = temp_path("tty.err");
    int status = spawn_with({binary(), "export", casing, "--format", "dot", "-o", "/dev/tty"}, [&] {
        ::setsid(); // no controlling terminal: /dev/tty is ENXIO
        int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(e, 2);
    });
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    const std::string said = slurp(err);
    EXPECT_EQ(said.find("FIFO"), std::string::npos) << said;
    EXPECT_NE(said.find("cannot write /dev/tty: No such device or address"), std::string::npos)
        << said;
    fs::remove(err);
}

// A 0444 journal was appended to by a root `--resume`; a file nobody may write is
// kept as it is, for the journal as for every output.
TEST(Faults, AJournalWithoutWritePermissionIsRefusedForRootToo) {
    const std::string journal = journal_after_t1("ro.journal");
    ASSERT_EQ(::chmod(journal.c_str(), 0444), 0);
    const std::string before = slurp(journal);
    auto r = spawn({binary(), "run", casing, "--journal", journal, "--resume"},
                   "{\"event\":\"succeeded\",\"task\":\"T2\"}\n");
    EXPECT_EQ(r.code(), 2) << r.err;
    EXPECT_NE(r.err.find("no one may write it"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(journal), before);
    ::chmod(journal.c_str(), 0644);
    fs::remove(journal);
}

// `check --smt2 DIR` with one query file read-only wrote the others and failed on
// that one: the directory held queries of two versions of the job. None is written.
TEST(Faults, CheckSmt2WritesEveryQueryOrNone) {
    const fs::path dir = temp_path("smt2-all");
    fs::remove_all(dir);
    fs::create_directories(dir);
    auto r = cli_run({"check", casing, "--smt2", dir.string()});
    ASSERT_EQ(r.code, 0) << r.err;
    const fs::path first = dir / "casing-assembly.scenario1.smt2",
                   second = dir / "casing-assembly.scenario2.smt2";
    ASSERT_TRUE(fs::exists(first));
    ASSERT_TRUE(fs::exists(second));
    std::ofstream(first.string(), std::ios::trunc) << "old\n";
    std::ofstream(second.string(), std::ios::trunc) << "old\n";
    ASSERT_EQ(::chmod(second.c_str(), 0444), 0);
    r = cli_run({"check", casing, "--smt2", dir.string()});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("no query file written"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(first.string()), "old\n");
    EXPECT_EQ(slurp(second.string()), "old\n");
    ::chmod(second.c_str(), 0644);
    fs::remove_all(dir);
}

// `blocked` says what stops the run with the actors present now, not that it is
// over: the actor joining again unblocks it (docs/cell.md#the-line-protocol).
TEST(Faults, ABlockedRunGoesOnWhenTheMissingActorJoins) {
    const std::string job = temp_path("blocked.job");
    std::ofstream(job) << "job \"b\"\nactor H human\nactor R robot optional\n"
                          "task A \"a\" by R\ntask B \"b\" by H after A final\n";
    auto r = spawn({binary(), "run", job}, "{\"event\":\"actor_lost\",\"actor\":\"R\"}\n"
                                           "{\"event\":\"actor_joined\",\"actor\":\"R\"}\n"
                                           "{\"event\":\"succeeded\",\"task\":\"A\"}\n"
                                           "{\"event\":\"succeeded\",\"task\":\"B\"}\n");
    EXPECT_EQ(r.code(), 0) << r.err;
    auto blocked = r.out.find("\"event\":\"blocked\"");
    ASSERT_NE(blocked, std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\"task\":\"A\"", blocked), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\"event\":\"finished\"", blocked), std::string::npos) << r.out;
    // the input ending while it is blocked is exit 1, as the docs say
    r = spawn({binary(), "run", job}, "{\"event\":\"actor_lost\",\"actor\":\"R\"}\n");
    EXPECT_EQ(r.code(), 1) << r.out;
    fs::remove(job);
}

// ------------------------------------------------------ time bounds on large jobs

// The single points of failure, by the definition: every task failed
// non-restorably in every scenario's nominal run, the first scenario it blocks.
std::vector<std::pair<TaskId, std::string>> single_points_by_definition(const Job& job) {
    std::vector<std::pair<TaskId, std::string>> out;
    auto space = scenario_space(job, 4096);
    for (TaskId t = 0; t < job.top_level_count(); ++t)
        for (const Scenario& s : space) {
            auto nominal = simulate(job, s, {});
            if (!nominal.ok() || !nominal.value().summary.finished)
                continue;
            SimulationScript script;
            script.failures[std::string(job.id(t))] = {FailureKind::non_restorable};
            auto sim = simulate(job, s, script);
            if (sim.ok() && !sim.value().summary.finished) {
                out.emplace_back(t, describe(job, s));
                break;
            }
        }
    return out;
}

// The search checks only tasks a scenario's nominal run starts (a task it never
// starts cannot fail in it): the same points as the definition, on every model.
TEST(Faults, SinglePointsOfFailureCheckOnlyStartedTasksAndFindWhatTheDefinitionFinds) {
    std::vector<std::string> files = jobs_in("models/regressions");
    for (const char* m : {"models/casing-assembly.job", "models/casing-assembly-parallel.job",
                          "models/gearbox-assembly.job", "models/figure-1.job"})
        files.push_back(source_path(m));
    for (const auto& file : files) {
        Job job = parse_ok(slurp(file));
        std::vector<std::pair<TaskId, std::string>> found;
        bool complete = false;
        for (const auto& p : verify::single_points_of_failure(
                 job, {}, std::chrono::steady_clock::time_point::max(), complete))
            found.emplace_back(p.task, describe(job, p.scenario));
        EXPECT_TRUE(complete) << file;
        EXPECT_EQ(found, single_points_by_definition(job)) << file;
    }
}

// `verify --max-time 5` on a 1,000-task job took 21 s: the single points of
// failure ignored the bound. Past it they stop, and the report says incomplete.
TEST(Faults, TheTimeBoundStopsTheSinglePointsOfFailureAndTheReportSaysSo) {
    Job job = parse_ok(slurp(casing));
    bool complete = true;
    auto none =
        verify::single_points_of_failure(job, {}, std::chrono::steady_clock::now(), complete);
    EXPECT_FALSE(complete);
    EXPECT_TRUE(none.empty());
    verify::VerifyOptions o;
    o.max_seconds = 1e-9; // passed at once
    o.spin = false;
    o.strict = true;
    auto r = verify::verify_job(job, o);
    EXPECT_FALSE(r.single_points_complete);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.verdict, verify::Verdict::holds);
    auto cli = cli_run({"verify", casing, "--engine", "explore", "--max-time", "0.000001",
                        "--no-progress", "--json"});
    EXPECT_EQ(cli.code, 1) << cli.err;
    auto j = nlohmann::json::parse(cli.out);
    EXPECT_EQ(j["single_points_complete"], false);
    EXPECT_NE(j["result"], "holds");
    cli = cli_run(
        {"verify", casing, "--engine", "explore", "--max-time", "0.000001", "--no-progress"});
    EXPECT_NE(cli.out.find("single points of failure: none found (the search stopped at the "
                           "time bound: incomplete)"),
              std::string::npos)
        << cli.out;
    // without a bound the same job's search is complete
    auto full = cli_run({"verify", casing, "--engine", "explore", "--no-progress", "--json"});
    EXPECT_EQ(nlohmann::json::parse(full.out)["single_points_complete"], true);
}

// `schedule --timeout 2000` on a 1,000-task job took 5 s: the limit was Z3's per
// query, and the encoding (quadratic pairs, two seconds) and the adding of its
// assertions were not counted. The limit bounds the whole call: a deadline that
// has passed gives "timed out" however large the job, and a job small enough is
// answered within it.
TEST(Faults, ScheduleTimeoutBoundsTheEncodingToo) {
    std::string text = "job \"wide\"\nactor H human\nactor R robot\n";
    const int n = 600;
    for (int i = 0; i < n; ++i)
        text += "task T" + std::to_string(i) + " \"t\" by " + (i % 2 ? "H" : "R") +
                (i ? " after T" + std::to_string(i - 1) : std::string()) + " duration " +
                std::to_string(1 + i % 5) + (i == n - 1 ? " final" : "") + "\n";
    Job job = parse_ok(text);
    verify::ScheduleOptions o;
    o.timeout_ms = 1;
    auto r = verify::z3_schedule(job, full_scenario(job), o);
    EXPECT_TRUE(r.timed_out);
    EXPECT_TRUE(r.schedule.empty());
    o.optimal = true;
    r = verify::z3_schedule(job, full_scenario(job), o);
    EXPECT_TRUE(r.timed_out);
    // the casing job, with time enough
    Job small = parse_ok(slurp(casing));
    o.timeout_ms = 60000;
    o.optimal = false;
    r = verify::z3_schedule(small, full_scenario(small), o);
    EXPECT_FALSE(r.timed_out);
    EXPECT_TRUE(r.feasible);
}

// ------------------------------------------------------ the fresh hostile re-check

// `check --smt2 DIR` with one query's name taken by a directory or a FIFO nobody
// reads replaced the queries before it and failed on that one. None is replaced.
TEST(Faults, CheckSmt2ReplacesNoQueryWhenOneNameIsADirectoryOrAFifo) {
    const fs::path dir = temp_path("smt2-kinds");
    fs::remove_all(dir);
    fs::create_directories(dir);
    ASSERT_EQ(cli_run({"check", casing, "--smt2", dir.string()}).code, 0);
    const fs::path first = dir / "casing-assembly.scenario1.smt2",
                   second = dir / "casing-assembly.scenario2.smt2",
                   third = dir / "casing-assembly.scenario3.smt2";
    for (const auto& f : {first, third})
        std::ofstream(f.string(), std::ios::trunc) << "old\n";
    fs::remove(second);
    fs::create_directory(second);
    auto r = cli_run({"check", casing, "--smt2", dir.string()});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("no query file written"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(first.string()), "old\n");
    EXPECT_EQ(slurp(third.string()), "old\n");
    fs::remove(second);
    ASSERT_EQ(::mkfifo(second.c_str(), 0600), 0);
    r = cli_run({"check", casing, "--smt2", dir.string()});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("a FIFO that nobody reads"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(first.string()), "old\n");
    EXPECT_EQ(slurp(third.string()), "old\n");
    // no temporary file left
    for (const auto& e : fs::directory_iterator(dir))
        EXPECT_EQ(e.path().filename().string().find(".hrcplan-"), std::string::npos) << e.path();
    fs::remove_all(dir);
}

// `run --journal j --resume 2>> j` refused the journal as standard error, in a
// message on standard error, which went into the journal and damaged it. The
// refusal goes to standard output; `check bad.job 2>> bad.job` likewise.
TEST(Faults, StandardErrorOnTheJournalOrAnInputIsRefusedWithoutWritingThere) {
    const std::string journal = journal_after_t1("stderr.journal");
    const std::string before = slurp(journal);
    const std::string out = temp_path("stderr.out");
    int status = spawn_with({binary(), "run", casing, "--journal", journal, "--resume"}, [&] {
        int e = ::open(journal.c_str(), O_WRONLY | O_APPEND);
        dup2(e, 2);
        int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(o, 1);
        int null = ::open("/dev/null", O_RDONLY);
        dup2(null, 0);
    });
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    EXPECT_EQ(slurp(journal), before);
    EXPECT_NE(slurp(out).find("is the file of standard error"), std::string::npos) << slurp(out);
    auto r = spawn({binary(), "run", casing, "--journal", journal, "--resume"});
    EXPECT_EQ(r.code(), 0) << r.err;
    const std::string job = temp_path("stderr-in.job");
    std::ofstream(job) << "job \"x\"\nactor H human\ntask A \"a\" by H after B final\n";
    const std::string job_before = slurp(job);
    status = spawn_with({binary(), "check", job}, [&] {
        int e = ::open(job.c_str(), O_WRONLY | O_APPEND);
        dup2(e, 2);
        int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(o, 1);
    });
    EXPECT_EQ(WEXITSTATUS(status), 2);
    EXPECT_EQ(slurp(job), job_before);
    EXPECT_NE(slurp(out).find("standard error is a file this command reads"), std::string::npos);
    for (const auto& p : {journal, out, job})
        fs::remove(p);
}

// `simulate --gantt ""`, `schedule --smt2 ""`, `replay --smt2 ""`, `export --trace ""`
// ran as if no path was given (exit 0): a script with an unset $OUT believed it
// had written a file.
TEST(Faults, EveryEmptyPathIsAUsageError) {
    const std::string trace = temp_path("empty.trace");
    std::ofstream(trace) << "0 1 H T1\n";
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"simulate", casing, "--gantt", ""},
          std::vector<std::string>{"schedule", casing, "--smt2", ""},
          std::vector<std::string>{"replay", casing, trace, "--smt2", ""},
          std::vector<std::string>{"export", casing, "--format", "dot", "--trace", ""}}) {
        auto r = cli_run(args);
        EXPECT_EQ(r.code, 2) << args[0] << ": " << r.err;
    }
    fs::remove(trace);
}

// A journal write failure quoted a megabyte id whole on standard error.
TEST(Faults, AHugeIdIsQuotedByItsFirstBytesInTheJournalFailureMessage) {
    const std::string journal = temp_path("huge-id.journal");
    fs::remove(journal);
    const std::string id(500000, 'a');
    // the header fits under the limit, the event's line does not
    auto r = spawn({binary(), "run", casing, "--journal", journal},
                   "{\"event\":\"succeeded\",\"id\":\"" + id + "\",\"task\":\"T1\"}\n", 4096, true);
    EXPECT_EQ(r.code(), 2) << r.err.substr(0, 300);
    EXPECT_LT(r.err.size(), 1000u);
    EXPECT_NE(r.err.find("(500002 bytes)"), std::string::npos) << r.err.substr(0, 300);
    fs::remove(journal);
}

// verify counts the static errors only; the warnings' checks (a Z3 query a task
// below 2,000 tasks) are not run, and Z3's scenario checks keep to --max-time.
// The count is check's, on every model.
TEST(Faults, VerifysStaticErrorCountIsChecksWithoutTheWarningsChecks) {
    std::vector<std::string> files = jobs_in("models/regressions");
    for (const auto& f : jobs_in("models/broken"))
        files.push_back(f);
    for (const char* m :
         {"models/casing-assembly.job", "models/gearbox-assembly.job", "models/figure-1.job"})
        files.push_back(source_path(m));
    int with_errors = 0;
    for (const auto& file : files) {
        auto parsed = parse_job(slurp(file));
        if (!parsed.job)
            continue; // a syntax error: check's business, before any verify
        const Job& job = *parsed.job;
        const std::size_t expected = verify::check_job(job).error_count();
        EXPECT_EQ(verify::static_error_count(job, std::chrono::steady_clock::time_point::max()),
                  expected)
            << file;
        with_errors += expected > 0;
    }
    EXPECT_GT(with_errors, 0) << "no model with a static error: the test compares nothing";
}

// After a power loss a filesystem can leave a journal's new length with zeros
// where the last, never acknowledged, line was: resume refused it as damaged. Zeros
// after complete lines are a torn tail, dropped; a file of zeros alone is no journal.
TEST(Faults, ZerosAfterTheLastCompleteLineAreATornTailAndAFileOfZerosIsNoJournal) {
    const std::string journal = journal_after_t1("zeros.journal");
    const std::string whole = slurp(journal);
    std::ofstream(journal, std::ios::app | std::ios::binary) << std::string(64, '\0');
    auto r = spawn({binary(), "run", casing, "--journal", journal, "--resume"});
    EXPECT_EQ(r.code(), 0) << r.err;
    EXPECT_NE(r.err.find("dropped the last line"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("\"events\":1"), std::string::npos) << r.out;
    EXPECT_EQ(slurp(journal), whole);
    const std::string zeros = temp_path("zeros-only");
    std::ofstream(zeros, std::ios::binary) << std::string(100, '\0');
    r = spawn({binary(), "run", casing, "--journal", zeros, "--resume"});
    EXPECT_EQ(r.code(), 1) << r.err;
    EXPECT_EQ(fs::file_size(zeros), 100u);
    fs::remove(journal);
    fs::remove(zeros);
}

} // namespace
