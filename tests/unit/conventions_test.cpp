// Issue 14: the command line's conventions. Exit codes, `-` for standard input,
// unknown words named with a suggestion, diagnostics on stderr at the task's
// definition, picture outputs that refuse a format they do not write, traces of
// `hrcplan run` coloured by fate, and the report's provenance. Issue 27: comments
// cite the docs by anchors that exist.
#include "cli_run.hpp"
#include "test_util.hpp"

#include "cli/commands.hpp"
#include "cli/digest.hpp"
#include "cli/driver.hpp"
#include "cli/pictures.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/version.hpp>

#include <nlohmann/json.hpp>

#include <cctype>
#include <filesystem>
#include <map>
#include <optional>
#include <regex>
#include <set>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

struct Out {
    int code;
    std::string out, err;
};

Out cli(std::vector<std::string> args, const std::string& input = "") {
    std::ostringstream out, err;
    std::istringstream in(input);
    int code = cli::run(args, out, err, in);
    return {code, out.str(), err.str()};
}

std::string temp(const std::string& name, const std::string& text = "") {
    auto p = std::filesystem::temp_directory_path() /
             ("hrcplan-conv-" + std::to_string(::getpid()) + "-" + name);
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
}

const std::string casing = source_path("models/casing-assembly.job");

// ------------------------------------------------------------- exit codes

TEST(Conventions, CheckJsonOfAMissingFileIsExitTwoWithAMessageAndNoJson) {
    auto r = cli({"check", "--json", "/nonexistent/missing.job"});
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(r.out, ""); // not `[]`: nothing was checked
    EXPECT_NE(r.err.find("cannot read /nonexistent/missing.job"), std::string::npos) << r.err;
}

TEST(Conventions, EveryCommandExitsTwoOnAnUnreadableInput) {
    for (const char* cmd : {"check", "fmt", "simulate", "schedule", "verify", "export", "run"}) {
        auto r = cli({cmd, "/nonexistent/missing.job"});
        EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
        EXPECT_NE(r.err.find("cannot read /nonexistent/missing.job"), std::string::npos)
            << cmd << ": " << r.err;
    }
}

TEST(Conventions, HelpDocumentsTheExitCodesAndTheDefaults) {
    auto r = cli({"--help"});
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("Exit codes (every command): 0 ok; 1 findings"), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("3 an internal error"), std::string::npos);
    auto s = cli({"simulate", "--help"});
    EXPECT_NE(s.out.find("(default 16)"), std::string::npos) << s.out;
    EXPECT_NE(s.out.find("default: every human at the top of its levels"), std::string::npos)
        << s.out;
    EXPECT_NE(cli({"schedule", "--help"}).out.find("default 60000"), std::string::npos);
    EXPECT_NE(cli({"export", "--help"}).out.find("(default 2)"), std::string::npos);
    EXPECT_NE(cli({"replay", "--help"}).out.find("default: the trace's own scenario line"),
              std::string::npos);
    EXPECT_NE(cli({"verify", "--help"}).out.find("(default 2)"), std::string::npos);
}

// ------------------------------------------------------- standard input

TEST(Conventions, DashReadsStandardInputInEveryCommandThatTakesAFile) {
    std::string job = slurp(casing);
    auto c = cli({"check", "-"}, job);
    EXPECT_EQ(c.code, 0) << c.err;
    EXPECT_NE(c.out.find("<stdin>: ok: 15 tasks"), std::string::npos) << c.out;
    auto f = cli({"fmt", "--check", "-"}, job);
    EXPECT_EQ(f.code, 0) << f.err;
    EXPECT_EQ(cli({"simulate", "-"}, job).code, 0);
    EXPECT_EQ(cli({"schedule", "-", "--level", "2"}, job).code, 0);
    auto e = cli({"export", "-", "--format", "dot"}, job);
    EXPECT_EQ(e.code, 0) << e.err;
    EXPECT_NE(e.out.find("digraph"), std::string::npos);
    EXPECT_EQ(
        cli({"verify", "-", "--engine", "explore", "--max-failures", "1", "--no-progress"}, job)
            .code,
        0);
    // replay: the trace from standard input
    auto trace = cli({"simulate", casing, "--json"});
    auto rp = cli({"replay", casing, "-"}, trace.out);
    EXPECT_EQ(rp.code, 0) << rp.err;
    // export --trace -
    auto t = cli({"export", casing, "--format", "dot", "--trace", "-"}, trace.out);
    EXPECT_EQ(t.code, 0) << t.err;
    EXPECT_NE(t.out.find("coloured by the run"), std::string::npos);
    // standard input is read once
    auto twice = cli({"check", "-", "-"}, job);
    EXPECT_EQ(twice.code, 2);
    EXPECT_NE(twice.err.find("standard input was already read"), std::string::npos) << twice.err;
    // run: standard input carries the events
    EXPECT_EQ(cli({"run", "-"}, job).code, 2);
}

TEST(Conventions, DiagnosticsOfStandardInputSayStdinLineColumn) {
    auto r = cli({"check", "-"}, slurp(source_path("models/broken/syntax.job")));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("<stdin>:4:17: error: expected 'by'"), std::string::npos) << r.err;
    auto j = cli({"check", "--json", "-"}, slurp(source_path("models/broken/syntax.job")));
    auto v = nlohmann::json::parse(j.out);
    ASSERT_FALSE(v.empty());
    EXPECT_EQ(v[0]["file"], "<stdin>");
    auto f = cli({"fmt", "-"}, slurp(source_path("models/broken/syntax.job")));
    EXPECT_NE(f.err.find("<stdin>:4:17: error:"), std::string::npos) << f.err;
    EXPECT_EQ(cli({"fmt", "-i", "-"}, slurp(casing)).code, 2);
}

// ---------------------------------------------------------- unknown words

TEST(Conventions, AnUnknownCommandIsNamedWithTheClosestOne) {
    auto r = cli({"chek", casing});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("hrcplan: unknown command 'chek'; did you mean 'check'?"),
              std::string::npos)
        << r.err;
    auto v = cli({"verfy"});
    EXPECT_NE(v.err.find("unknown command 'verfy'; did you mean 'verify'?"), std::string::npos)
        << v.err;
    // far from every command: named, nothing suggested
    auto b = cli({"frobnicate"});
    EXPECT_EQ(b.code, 2);
    EXPECT_NE(b.err.find("unknown command 'frobnicate'"), std::string::npos) << b.err;
    EXPECT_EQ(b.err.find("did you mean"), std::string::npos) << b.err;
}

TEST(Conventions, AnUnknownOptionIsNamedWithTheClosestOneOfItsCommand) {
    auto r = cli({"check", "--jsn", casing});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("unknown option '--jsn' of 'hrcplan check'; did you mean '--json'?"),
              std::string::npos)
        << r.err;
    auto s = cli({"simulate", casing, "--max-failure", "3"});
    EXPECT_EQ(s.code, 2);
    EXPECT_NE(
        s.err.find(
            "unknown option '--max-failure' of 'hrcplan simulate'; did you mean '--max-failures'?"),
        std::string::npos)
        << s.err;
    // an option's value is not taken for a word: a negative number, a value that looks like an
    // option
    auto v = cli({"verify", casing, "--engine", "explore", "--max-failures", "1", "--no-progres"});
    EXPECT_NE(
        v.err.find(
            "unknown option '--no-progres' of 'hrcplan verify'; did you mean '--no-progress'?"),
        std::string::npos)
        << v.err;
    EXPECT_EQ(cli::closest("chek", {"check", "fmt"}), std::optional<std::string>("check"));
    EXPECT_EQ(cli::closest("xyz", {"check", "fmt"}), std::nullopt);
    EXPECT_EQ(cli::edit_distance("kitten", "sitting"), 3u);
}

TEST(Conventions, AnOptionGivenTwiceIsSaidInOurWords) {
    auto r = cli({"verify", casing, "--max-failures", "1", "--max-failures", "2"});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--max-failures: given 2 times; it takes one value"), std::string::npos)
        << r.err;
    EXPECT_EQ(r.err.find("At Most"), std::string::npos) << r.err;
    EXPECT_EQ(cli::plain_parse_error("something else"), "something else");
}

// ------------------------------------------- diagnostics at the definition

// T0 (line 4) by R and nothing recovers it: a single point of failure
const std::string spof_job = "job \"chain\"\nactor H human\nactor R robot\ntask T0 \"t\" by R\n"
                             "task F \"f\" by H after T0 final\n";

TEST(Conventions, CheckDiagnosticsGoToStandardErrorInGnuFormat) {
    auto r = cli({"check", source_path("models/broken/cycle.job")});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("cycle.job:"), std::string::npos);
    EXPECT_NE(r.err.find(": error: precedence cycle"), std::string::npos) << r.err;
    EXPECT_EQ(r.out.find("error: precedence cycle"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("cycle.job: 1 error"), std::string::npos)
        << r.out; // the summary stays on stdout
}

TEST(Conventions, VerifyPointsASinglePointOfFailureAtItsTask) {
    std::string file = temp("spof.job", spof_job);
    auto r = cli({"verify", file, "--engine", "explore", "--no-progress"});
    EXPECT_EQ(r.code, 0) << r.err; // a finding, not an error, without --strict
    std::regex line(std::regex_replace(file, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") +
                    R"(:4:[0-9]+: warning: T0 is a single point of failure in scenario)");
    EXPECT_TRUE(std::regex_search(r.err, line)) << r.err;
    auto s = cli({"verify", file, "--engine", "explore", "--no-progress", "--strict"});
    EXPECT_EQ(s.code, 1);
    EXPECT_NE(s.err.find(":4:"), std::string::npos);
    EXPECT_NE(s.err.find(": error: T0 is a single point of failure"), std::string::npos) << s.err;
    EXPECT_NE(s.err.find(": error: failure set {T0 "), std::string::npos) << s.err;
    // --json: the same findings, as check --json writes diagnostics
    auto j = cli({"verify", file, "--engine", "explore", "--no-progress", "--strict", "--json"});
    auto v = nlohmann::json::parse(j.out);
    ASSERT_TRUE(v["findings"].is_array());
    ASSERT_FALSE(v["findings"].empty());
    EXPECT_EQ(v["findings"][0]["file"], file);
    EXPECT_EQ(v["findings"][0]["line"], 4);
    EXPECT_EQ(v["findings"][0]["severity"], "error");
    EXPECT_EQ(v["findings"][0]["code"], "single-point-of-failure");
}

TEST(Conventions, VerifyPointsACounterexampleAtTheTaskItIsAbout) {
    std::string file = source_path("models/broken-runtime/failure-then-loss.job");
    auto r = cli({"verify", file, "--engine", "explore", "--no-progress"});
    EXPECT_EQ(r.code, 1);
    std::smatch m;
    std::regex located(
        R"(failure-then-loss\.job:([0-9]+):([0-9]+): error: (I[1-7]) \([^)]*\) fails in scenario)");
    ASSERT_TRUE(std::regex_search(r.err, m, located)) << r.err;
    // the line is a task's definition
    auto parsed = parse_job(slurp(file));
    ASSERT_TRUE(parsed.job);
    bool at_task = false;
    for (TaskId t = 0; t < parsed.job->top_level_count(); ++t)
        at_task =
            at_task || parsed.job->pos(t).line == static_cast<std::uint32_t>(std::stoul(m[1]));
    EXPECT_TRUE(at_task) << m[0];
}

// -------------------------------------------------------------- pictures

TEST(Conventions, PictureOutputsRefuseAnExtensionTheyDoNotWrite) {
    auto g = cli({"simulate", casing, "--gantt", temp("g.png")});
    EXPECT_EQ(g.code, 2);
    EXPECT_NE(g.err.find("--gantt"), std::string::npos);
    EXPECT_NE(g.err.find("*.svg"), std::string::npos) << g.err;
    EXPECT_FALSE(std::filesystem::exists(temp("g.png")) &&
                 std::filesystem::file_size(temp("g.png")) > 0);
    EXPECT_EQ(cli({"simulate", casing, "--gantt", temp("g.SVG")}).code, 0);
    EXPECT_EQ(cli({"export", casing, "--format", "svg", "-o", temp("x.png")}).code, 2);
    auto h =
        cli({"verify", casing, "--engine", "explore", "--no-progress", "--html", temp("r.pdf")});
    EXPECT_EQ(h.code, 2);
    EXPECT_NE(h.err.find("*.html"), std::string::npos) << h.err;
}

TEST(Conventions, GraphNodesShowDescriptionActorDurationAndResourcesAndTheLegendNamesEveryShape) {
    auto r = cli({"export", casing, "--format", "dot"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(
        r.out.find(
            "label=\"T4\\nPick and place connector 1\\nR, duration 3, retries 1\\nuses fixture\""),
        std::string::npos)
        << r.out.substr(0, 3000);
    for (const char* key :
         {"\"choice point (|)\"", "\"all of (&)\"", "\"final task\"", "\"recovery block\""})
        EXPECT_NE(r.out.find(std::string("label=") + key), std::string::npos) << key;
}

TEST(Conventions, GanttRecoveryBarsNameTheTaskTheyRecoverAndTheAxisHasAUnit) {
    std::string path = temp("recovery.svg");
    auto r = cli({"simulate", casing, "--level", "1", "--fail", "T4=restorable,non_restorable",
                  "--gantt", path});
    ASSERT_EQ(r.code, 0) << r.err;
    std::string svg = slurp(path);
    EXPECT_NE(svg.find("data-recovers=\"T4\""), std::string::npos) << svg.substr(0, 3000);
    EXPECT_NE(svg.find(", recovering T4</title>"), std::string::npos);
    EXPECT_NE(svg.find(">time (the job's duration units)</text>"), std::string::npos);
}

TEST(Conventions, TheOutputOfARunColoursFinishedTasksDoneNotRunning) {
    // T1 may be retried once
    const std::string text = "job \"chain\"\nactor H human\nactor R robot\ntask T0 \"t\" by R\n"
                             "task T1 \"t\" by H after T0 retries 1\ntask T2 \"t\" by H after T1\n"
                             "task F \"f\" by H after T2 final\n";
    std::string file = temp("chain.job", text);
    std::vector<nlohmann::json> lines;
    cli::Driver driver{[&](const nlohmann::json& j) { lines.push_back(j); }};
    cli::DriverOptions o;
    o.file = file;
    std::ostringstream err;
    ASSERT_EQ(driver.open(o, err), 0) << err.str();
    std::size_t n = 0;
    driver.feed(R"({"event":"succeeded","task":"T0"})", ++n);
    driver.feed(R"({"event":"failed","task":"T1","kind":"restorable"})", ++n);
    driver.feed(R"({"event":"succeeded","task":"T1"})", ++n);
    driver.feed(R"({"event":"succeeded","task":"T2"})", ++n);
    driver.feed(R"({"event":"succeeded","task":"F"})", ++n);
    ASSERT_TRUE(driver.finished()) << err.str();
    std::string output;
    for (const auto& j : lines)
        output += j.dump() + "\n";
    auto parsed = parse_job(text);
    ASSERT_TRUE(parsed.job);
    std::ostringstream e;
    auto marks = cli::marks_from_trace(*parsed.job, "run.jsonl", output, e);
    ASSERT_TRUE(marks) << e.str();
    using O = verify::TaskMark::Outcome;
    for (const char* t : {"T0", "T1", "T2", "F"})
        EXPECT_EQ(marks->at(t).outcome, O::done) << t << "\n" << output;
    EXPECT_TRUE(marks->at("T1").failed_once) << output; // started again: its first attempt failed
    EXPECT_FALSE(marks->at("T0").failed_once);
    // a run that stops midway: what was last started is running, what is after it never started
    std::string half;
    for (const auto& j : lines) {
        half += j.dump() + "\n";
        if (j.value("event", "") == "start" && j.value("task", "") == "T2")
            break;
    }
    auto partial = cli::marks_from_trace(*parsed.job, "run.jsonl", half, e);
    ASSERT_TRUE(partial);
    EXPECT_EQ(partial->at("T1").outcome, O::done);
    EXPECT_EQ(partial->at("T2").outcome, O::running);
    EXPECT_EQ(partial->count("F"), 0u);
}

// a fresh journal of `job` (its path) with these events, as `hrcplan run --journal` writes it
static ::testing::AssertionResult write_journal(const std::string& job, const std::string& journal,
                                                const std::vector<std::string>& events) {
    std::filesystem::remove(journal);
    cli::Driver driver{[](const nlohmann::json&) {}};
    cli::DriverOptions o;
    o.file = job;
    o.journal_path = journal;
    std::ostringstream err;
    if (driver.open(o, err) != 0)
        return ::testing::AssertionFailure() << err.str();
    std::size_t n = 0;
    for (const auto& e : events)
        driver.feed(e, ++n);
    return ::testing::AssertionSuccess();
}

// the attribute line of task `id` in a dot text
static std::string dot_line(const std::string& dot, const std::string& id) {
    auto at = dot.find("  \"" + id + "\" [");
    return at == std::string::npos ? std::string() : dot.substr(at, dot.find('\n', at) - at);
}

TEST(Conventions, TheJournalOfARunColoursTasksByFate) {
    std::string file = temp("journal-chain.job", chain_job(2, false));
    std::string journal = temp("chain.journal");
    ASSERT_TRUE(write_journal(
        file, journal,
        {R"({"event":"succeeded","task":"T0"})", R"({"event":"succeeded","task":"T1"})"}));
    auto parsed = parse_job(chain_job(2, false));
    ASSERT_TRUE(parsed.job);
    std::ostringstream e;
    auto marks = cli::marks_from_trace(*parsed.job, journal, slurp(journal), e);
    ASSERT_TRUE(marks) << e.str();
    EXPECT_EQ(marks->at("T0").outcome, verify::TaskMark::Outcome::done);
    EXPECT_EQ(marks->at("T1").outcome, verify::TaskMark::Outcome::done);
    EXPECT_EQ(marks->count("F"), 0u); // never started: white
    // and through the command line
    auto r = cli({"export", file, "--format", "dot", "--trace", journal});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("(done)"), std::string::npos);
    // replayed through the core, the journal also says what was started and not finished
    EXPECT_NE(dot_line(r.out, "F").find("fillcolor=\"#fff3b0\""), std::string::npos) << r.out;
}

TEST(Conventions, AJournalReplayedThroughTheCoreShowsDiscardedAndAbandonedTasks) {
    // abandon.job: when C is done, X decides F's choice; the robot's long A is abandoned
    // while it runs and Y, never started, is discarded
    std::string job = source_path("models/regressions/abandon.job");
    std::string journal = temp("abandon.journal");
    ASSERT_TRUE(write_journal(job, journal, {R"({"event":"succeeded","task":"C"})"}));
    ASSERT_NE(slurp(journal).find("\"task\":\"C\""), std::string::npos);
    auto r = cli({"export", job, "--format", "dot", "--trace", journal});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(dot_line(r.out, "C").find("#b7e4c7"), std::string::npos) << r.out; // done
    EXPECT_NE(dot_line(r.out, "A").find("#f5b041"), std::string::npos) << r.out; // abandoned
    EXPECT_NE(dot_line(r.out, "Y").find("#e0e0e0"), std::string::npos) << r.out; // discarded
    EXPECT_NE(dot_line(r.out, "X").find("#fff3b0"), std::string::npos) << r.out; // running
    EXPECT_NE(dot_line(r.out, "F").find("#ffffff"), std::string::npos) << r.out; // not reached
    // a journal of another job's text is refused with its position, not drawn
    std::string other = temp("abandon-changed.job", slurp(job) + "\n# changed\n");
    auto bad = cli({"export", other, "--format", "dot", "--trace", journal});
    EXPECT_EQ(bad.code, 1) << bad.out;
    EXPECT_NE(bad.err.find("abandon.journal:1:1: error:"), std::string::npos) << bad.err;
}

// ---------------------------------------------------------- the report

TEST(Conventions, TheReportMarksTheTasksOfTheMinimalFailureSetsInTheGraph) {
    // F alone is a single point of failure; A and B fail together: a failure set of two
    std::string file = temp("two-ways.job", "job \"two ways\"\nactor H human\nactor R robot\n"
                                            "task A \"a\" by R\ntask B \"b\" by H\n"
                                            "task F \"f\" by H after A | B final\n");
    std::string page = temp("two-ways.html");
    auto r = cli({"verify", file, "--engine", "explore", "--no-progress", "--html", page});
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    std::string html = slurp(page);
    auto graph = html.substr(html.find("id=\"job-graph\""));
    graph = std::regex_replace(graph.substr(0, graph.find("</svg>")), std::regex("&#45;"),
                               "-"); // Graphviz's escape
    // Graphviz's node groups: <g id="nodeN" class="node CLASS"><title>ID</title>
    auto node_class = [&](const std::string& id) {
        std::smatch m;
        std::regex re("<g id=\"node[0-9]+\" class=\"node([^\"]*)\">\\s*<title>" + id + "</title>");
        return std::regex_search(graph, m, re) ? std::string(m[1]) : std::string("(none)");
    };
    EXPECT_EQ(node_class("F"), " spof");
    EXPECT_EQ(node_class("A"), " failure-set");
    EXPECT_EQ(node_class("B"), " failure-set");
    // set 1 is {F fails} (F is marked as the single point of failure), set 2 {A, B}
    EXPECT_NE(graph.find("failure set 2"), std::string::npos);
    // the table numbers the set that the graph names
    std::smatch row;
    ASSERT_TRUE(std::regex_search(
        html, row,
        std::regex(R"re(<tr id="failure-set-2"><td class="num">2</td><td>([^<]*)</td>)re")));
    EXPECT_NE(row[1].str().find("A"), std::string::npos) << row[1];
    EXPECT_NE(row[1].str().find("B"), std::string::npos) << row[1];
}

TEST(Conventions, TheReportCarriesVersionHashDateOptionsAndTheJobsOwnTaskCount) {
    std::string page = temp("report.html");
    auto r = cli({"verify", casing, "--engine", "explore", "--no-progress", "--max-failures", "1",
                  "--html", page});
    ASSERT_EQ(r.code, 0) << r.err;
    std::string html = slurp(page);
    EXPECT_NE(html.find(std::string("<td id=\"version\">") + HRCPLAN_VERSION + "</td>"),
              std::string::npos);
    EXPECT_NE(html.find("<td id=\"sha256\"><code>" + cli::sha256_hex(slurp(casing)) + "</code>"),
              std::string::npos);
    EXPECT_TRUE(
        std::regex_search(html, std::regex(R"(<td id="date">[0-9]{4}-[0-9]{2}-[0-9]{2} )")));
    EXPECT_NE(html.find("<td id=\"options\"><code>--engine explore --max-failures 1</code>"),
              std::string::npos);
    EXPECT_NE(html.find("<span id=\"task-count\">15 tasks</span>"),
              std::string::npos); // as check says
}

TEST(Conventions, TheReportMarksSinglePointsOfFailureInTheGraph) {
    std::string file = temp("spof2.job", spof_job);
    std::string page = temp("spof.html");
    auto r = cli({"verify", file, "--engine", "explore", "--no-progress", "--html", page});
    ASSERT_EQ(r.code, 0) << r.err;
    std::string html = slurp(page);
    auto graph = html.find("id=\"job-graph\"");
    ASSERT_NE(graph, std::string::npos);
    auto end = html.find("</div>", graph);
    std::string svg = html.substr(graph, end - graph);
    EXPECT_NE(svg.find("class=\"node spof\""), std::string::npos) << svg.substr(0, 3000);
    EXPECT_NE(svg.find("single point of failure"), std::string::npos);
}

} // namespace

// ------------------------------------------- found by a new user's review

namespace {

TEST(Conventions, CharacterReferencesInDescriptionsAreShownAsWritten) {
    // Graphviz decodes &amp; in labels: a description's `&amp;` must stay `&amp;`
    std::string file = temp("entities.job", "job \"ent\"\nactor H human\n"
                                            "task A \"Tom &amp; Jerry &lt;b&gt;\" by H\n"
                                            "task B \"Salt & pepper <x>\" by H after A final\n");
    auto r = cli({"export", file, "--format", "svg"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find(">Tom &amp;amp; Jerry &amp;lt;b&amp;gt;</text>"), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find(">Salt &amp; pepper &lt;x&gt;</text>"), std::string::npos);
}

TEST(Conventions, ExportWritesNoFormatUnderAnotherFormatsNameAndRefusesOptionsItWouldIgnore) {
    EXPECT_EQ(cli({"export", casing, "--format", "dot", "-o", temp("graph.svg")}).code, 2);
    EXPECT_EQ(cli({"export", casing, "--format", "promela", "-o", temp("model.svg")}).code, 2);
    EXPECT_EQ(cli({"export", casing, "--format", "dot", "-o", temp("graph.gv")}).code, 0);
    EXPECT_EQ(cli({"export", casing, "--format", "promela", "-o", temp("model.txt")}).code,
              0); // any other name
    auto t = cli({"export", casing, "--format", "promela", "--trace", temp("no-such.json")});
    EXPECT_EQ(t.code, 2);
    EXPECT_NE(t.err.find("--trace is for --format dot or svg"), std::string::npos) << t.err;
    EXPECT_EQ(cli({"export", casing, "--format", "smt2", "--direction", "tb"}).code, 2);
    EXPECT_EQ(cli({"export", "-", "--format", "dot", "--trace", "-"}, slurp(casing)).code, 2);
    EXPECT_EQ(cli({"replay", "-", "-"}, slurp(casing)).code, 2);
}

TEST(Conventions, ATraceOfAnotherJobIsRefusedAndItsErrorsAreCapped) {
    // the ids overlap (A, B) but the actors do not: not this job's trace
    std::string job = temp("cut.job", "job \"cut\"\nactor H human\ntask A \"a\" by H\n"
                                      "task B \"b\" by H after A final\n");
    std::string trace = temp("other.trace", "0 1 R A\n1 2 H B\n");
    auto r = cli({"export", job, "--format", "dot", "--trace", trace});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("other.trace:1:5: error: the job has no actor 'R'"), std::string::npos)
        << r.err;
    std::string json = temp(
        "other.jsonl", "{\"event\":\"start\",\"task\":\"A\",\"actor\":\"Robot\",\"time\":0}\n");
    auto j = cli({"export", job, "--format", "dot", "--trace", json});
    EXPECT_EQ(j.code, 1);
    EXPECT_NE(j.err.find("the job has no actor 'Robot'"), std::string::npos) << j.err;
    // 30 bad lines: 20 errors, then how many more
    std::string many;
    for (int i = 0; i < 30; ++i)
        many += "0 1 H NOPE\n";
    auto m = cli({"export", job, "--format", "dot", "--trace", temp("many.trace", many)});
    EXPECT_EQ(m.code, 1);
    std::size_t lines = 0;
    for (auto at = m.err.find(": error: "); at != std::string::npos;
         at = m.err.find(": error: ", at + 1))
        ++lines;
    EXPECT_EQ(lines, 20u) << m.err;
    EXPECT_NE(m.err.find("10 more errors not shown"), std::string::npos) << m.err;
}

TEST(Conventions, TheGanttChartHasRoomForLongActorNamesAndNamesEveryRecoveryBar) {
    std::string job = temp("long-names.job",
                           "job \"names\"\nactor KUKA_LBR_iiwa_14_left_arm robot\nactor H human\n"
                           "task W1 \"weld\" by KUKA_LBR_iiwa_14_left_arm duration 6 retries 1 {\n"
                           "  restore {\n    task cool \"Let the torch cool\" by H\n  }\n}\n"
                           "task F \"f\" by H after W1 duration 30 final\n");
    std::string path = temp("long-names.svg");
    auto r = cli({"simulate", job, "--fail", "W1=restorable", "--gantt", path});
    ASSERT_EQ(r.code, 0) << r.err;
    std::string svg = slurp(path);
    // right-aligned at the margin: the margin holds the name at about 7 px a character
    std::smatch m;
    ASSERT_TRUE(std::regex_search(
        svg, m,
        std::regex(
            R"re(<text class="actor" x="([0-9.]+)"[^>]*>KUKA_LBR_iiwa_14_left_arm \(robot\)</text>)re")));
    EXPECT_GE(std::stod(m[1]), 6.5 * std::string("KUKA_LBR_iiwa_14_left_arm (robot)").size())
        << m[0];
    // the one-unit recovery bar in a 43-unit run has no room for "W1: cool": it says W1
    auto bar = svg.find("data-task=\"W1.restore1.cool\"");
    ASSERT_NE(bar, std::string::npos);
    auto end = svg.find("</g>", bar);
    EXPECT_NE(svg.substr(bar, end - bar).find(">W1</text>"), std::string::npos)
        << svg.substr(bar, end - bar);
}

TEST(Conventions, TheReportLabelsASinglePointOfFailureWithItsFailureSetsAndHasLegendEntries) {
    // F is a single point of failure and in a failure set of its own: both are said
    std::string file = temp("fs-legend.job", "job \"two ways\"\nactor H human\nactor R robot\n"
                                             "task A \"a\" by R\ntask B \"b\" by H\n"
                                             "task F \"f\" by H after A | B final\n");
    std::string page = temp("fs-legend.html");
    ASSERT_EQ(cli({"verify", file, "--engine", "explore", "--no-progress", "--html", page}).code,
              0);
    std::string html = std::regex_replace(slurp(page), std::regex("&#45;"), "-");
    EXPECT_NE(html.find("single point of failure; failure set 1"), std::string::npos);
    EXPECT_NE(html.find(">in a failure set (its numbers)</text>"), std::string::npos);
    EXPECT_NE(html.find(">single point of failure</text>"),
              std::string::npos); // the legend's sample
}

} // namespace

// ------------------------------------- citations of the docs (issue 27, item 7)

namespace {

// GitHub's anchor of a Markdown heading: lower case; letters, digits, hyphens and
// underscores kept (bytes of UTF-8 letters too), spaces become hyphens, the rest
// (punctuation, backticks) is dropped: "## 11. Invariants I1-I7" -> 11-invariants-i1-i7.
std::string github_slug(const std::string& heading) {
    std::string slug;
    for (unsigned char c : heading) {
        if (std::isalnum(c) || c == '-' || c == '_' || c >= 0x80)
            slug += static_cast<char>(std::tolower(c));
        else if (c == ' ')
            slug += '-';
    }
    return slug;
}

// The anchors of a Markdown page: one per heading outside fenced code, a repeated
// one numbered as GitHub does (x, x-1, x-2, ...).
std::set<std::string> anchors_of(const std::string& text) {
    std::set<std::string> out;
    std::map<std::string, int> seen;
    std::istringstream in(text);
    bool fenced = false;
    static const std::regex heading(R"(^#{1,6}[ \t]+(.*?)[ \t#]*$)");
    for (std::string line; std::getline(in, line);) {
        if (!line.empty() && line.back() == '\r')
            line.pop_back();
        if (line.rfind("```", 0) == 0 || line.rfind("~~~", 0) == 0) {
            fenced = !fenced;
            continue;
        }
        std::smatch m;
        if (fenced || !std::regex_match(line, m, heading))
            continue;
        std::string slug = github_slug(m[1]);
        int n = seen[slug]++;
        out.insert(n == 0 ? slug : slug + "-" + std::to_string(n));
    }
    return out;
}

TEST(Conventions, CommentsCiteTheDocsByAnchorsThatExist) {
    // built from pieces, so that this file does not cite them itself
    const std::vector<std::string> gone = {std::string("SEMANTICS") + ".md",
                                           std::string("JOB-LANGUAGE") + ".md"};
    const std::regex cite(std::string("docs") + R"(/([A-Za-z0-9_.-]+)\.md#([A-Za-z0-9_-]+))");
    const std::filesystem::path root(HRCPLAN_SOURCE_DIR);
    // docs/<name>.md -> its anchors, or nothing when there is no such page
    std::map<std::string, std::optional<std::set<std::string>>> pages;
    std::vector<std::string> old_files, bad_cites;
    std::size_t files = 0, anchored = 0;
    for (const char* dir : {"include", "lib", "verify", "tools", "tests", "models"}) {
        auto it = std::filesystem::recursive_directory_iterator(root / dir);
        for (auto end = std::filesystem::recursive_directory_iterator(); it != end; ++it) {
            const std::string name = it->path().filename().string();
            if (it->is_directory()) {
                if (name.rfind("build", 0) == 0 || name == ".git")
                    it.disable_recursion_pending();
                continue;
            }
            if (!it->is_regular_file())
                continue;
            ++files;
            const std::string rel = std::filesystem::relative(it->path(), root).string();
            std::istringstream in(slurp(it->path().string()));
            std::size_t number = 0;
            for (std::string line; std::getline(in, line);) {
                const std::string at = rel + ":" + std::to_string(++number);
                for (const auto& g : gone)
                    if (line.find(g) != std::string::npos)
                        old_files.push_back(at + ": " + g);
                if (line.find("docs/") == std::string::npos)
                    continue;
                for (std::sregex_iterator m(line.begin(), line.end(), cite), e; m != e; ++m) {
                    const std::string page = "docs/" + (*m)[1].str() + ".md";
                    const std::string anchor = (*m)[2].str();
                    if (!pages.count(page)) {
                        const auto path = root / page;
                        pages[page] = std::filesystem::is_regular_file(path)
                                          ? std::optional(anchors_of(slurp(path.string())))
                                          : std::nullopt;
                    }
                    ++anchored;
                    if (!pages[page])
                        bad_cites.push_back(at + ": " + page + " is not in the repository");
                    else if (!pages[page]->count(anchor))
                        bad_cites.push_back(at + ": " + page + " has no heading #" + anchor);
                }
            }
        }
    }
    EXPECT_GT(files, 100u) << "the source tree was not found at " << root;
    EXPECT_GT(anchored, 50u) << "the comments cite the docs by anchors";
    auto listed = [](const std::vector<std::string>& v) {
        std::string s;
        for (const auto& x : v)
            s += "  " + x + "\n";
        return s;
    };
    EXPECT_TRUE(old_files.empty())
        << "cite docs/semantics.md or docs/language.md by their anchors, not the original "
           "contract's files (not in the repository):\n"
        << listed(old_files);
    EXPECT_TRUE(bad_cites.empty()) << "citations of the docs that lead nowhere:\n"
                                   << listed(bad_cites);
    // the slug is GitHub's
    EXPECT_EQ(github_slug("11. Invariants I1-I7"), "11-invariants-i1-i7");
    EXPECT_EQ(github_slug("Several processes, several machines: `--mpi` (Open MPI)"),
              "several-processes-several-machines---mpi-open-mpi");
    EXPECT_EQ(anchors_of("# A\n```\n# not a heading\n```\n## A\n").count("not-a-heading"), 0u);
    EXPECT_EQ(anchors_of("# A\n## A\n"), (std::set<std::string>{"a", "a-1"}));
}

} // namespace
