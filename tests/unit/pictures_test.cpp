// The pictures: export --format svg (Graphviz), coloured by a trace, and
// simulate --gantt.
#include "test_util.hpp"

#include "cli/commands.hpp"
#include "cli/pictures.hpp"

#include <hrcplan/verify/pictures.hpp>
#include <hrcplan/verify/spin.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

struct Out {
    int code;
    std::string out, err;
};

Out cli_run(std::vector<std::string> args) {
    std::ostringstream out, err;
    int code = cli::run(args, out, err);
    return {code, out.str(), err.str()};
}

std::string temp(const std::string& name) {
    return (std::filesystem::temp_directory_path() /
            ("hrcplan-pic-" + std::to_string(::getpid()) + "-" + name))
        .string();
}

const std::string casing = source_path("models/casing-assembly.job");

// the DOT attributes of one node
std::string node_line(const std::string& dot, const std::string& id) {
    std::istringstream s(dot);
    std::string l;
    while (std::getline(s, l))
        if (l.rfind("  \"" + id + "\" [", 0) == 0)
            return l;
    return {};
}

// a run with a restorable, then a non-restorable failure of T4 and R away 30-34
std::string casing_trace() {
    auto r = cli_run({"simulate", casing, "--level", "1", "--fail", "T4=restorable,non_restorable",
                      "--lose", "R@30", "--join", "R@34", "--json"});
    EXPECT_EQ(r.code, 0) << r.err;
    std::string path = temp("casing.jsonl");
    std::ofstream(path) << r.out;
    return path;
}

TEST(Pictures, TheGraphShowsActorsLevelsChoicePointsAndRecoveryBlocks) {
    auto r = cli_run({"export", casing, "--format", "dot"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(node_line(r.out, "T14").find("H, level 2"), std::string::npos)
        << node_line(r.out, "T14");
    EXPECT_NE(node_line(r.out, "T4").find(", retries 1"), std::string::npos)
        << node_line(r.out, "T4");
    EXPECT_EQ(node_line(r.out, "T14").find("retries"), std::string::npos);    // none: not said
    EXPECT_NE(node_line(r.out, "T14").find("#dbe9ff"), std::string::npos);    // human
    EXPECT_NE(node_line(r.out, "T4").find("#ffe3c2"), std::string::npos);     // robot
    EXPECT_NE(r.out.find("shape=diamond"), std::string::npos);                // choice points
    EXPECT_NE(r.out.find("label=\"restore path of T4\""), std::string::npos); // recovery blocks
    EXPECT_NE(r.out.find("label=\"legend\""), std::string::npos);
}

TEST(Pictures, SvgComesFromGraphvizWithEveryTask) {
    auto r = cli_run({"export", casing, "--format", "svg"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out.find("<?xml"), 0u);
    EXPECT_NE(r.out.find("<svg"), std::string::npos);
    for (const char* t : {"T1", "T4", "T15", "T4.restore.ask", "T4.correct.fix"})
        EXPECT_NE(r.out.find(std::string("<title>") + t + "</title>"), std::string::npos) << t;
}

TEST(Pictures, ATraceColoursEachTaskByWhatHappenedToIt) {
    auto trace = casing_trace();
    auto r = cli_run({"export", casing, "--format", "dot", "--trace", trace});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(node_line(r.out, "T4").find("fillcolor=\"#f4a3a3\""), std::string::npos)
        << node_line(r.out, "T4");
    EXPECT_NE(node_line(r.out, "T5").find("fillcolor=\"#b7e4c7\""), std::string::npos); // done
    EXPECT_NE(node_line(r.out, "T7").find("dashed"), std::string::npos);                // discarded
    EXPECT_NE(node_line(r.out, "T14").find("fillcolor=\"#e0e0e0\""),
              std::string::npos); // discarded
    EXPECT_NE(node_line(r.out, "T4.restore.ask").find("color=\"#1f5fbf\""),
              std::string::npos); // recovery
    EXPECT_NE(node_line(r.out, "T4.correct.fix").find("fillcolor=\"#b7e4c7\""), std::string::npos);
    auto svg = cli_run({"export", casing, "--format", "svg", "--trace", trace});
    ASSERT_EQ(svg.code, 0) << svg.err;
    EXPECT_NE(svg.out.find("#f4a3a3"), std::string::npos);
    // without a trace nothing is red
    EXPECT_EQ(cli_run({"export", casing, "--format", "dot"}).out.find("#f4a3a3"),
              std::string::npos);
}

TEST(Pictures, AFailureThenSuccessAndReplaysPlainTraceAreMarked) {
    Job job = parse_ok(slurp(casing));
    std::ostringstream err;
    auto m = cli::marks_from_trace(job, "t",
                                   "{\"event\":\"start\",\"task\":\"T1\"}\n"
                                   "{\"event\":\"failed\",\"task\":\"T1\"}\n"
                                   "{\"event\":\"succeeded\",\"task\":\"T1\"}\n"
                                   "{\"event\":\"start\",\"task\":\"T2\"}\n"
                                   "{\"event\":\"succeeded\",\"task\":\"T4.restore2.home\"}\n"
                                   "4 7 R T3\n",
                                   err);
    ASSERT_TRUE(m) << err.str();
    using O = verify::TaskMark::Outcome;
    EXPECT_EQ(m->at("T1").outcome, O::done);
    EXPECT_TRUE(m->at("T1").failed_once);
    EXPECT_EQ(m->at("T2").outcome, O::running);
    EXPECT_EQ(m->at("T3").outcome, O::done);
    EXPECT_EQ(m->at("T4.restore.home").outcome, O::done);
    EXPECT_TRUE(m->at("T4.restore.home").recovery);
    EXPECT_EQ(m->count("T5"), 0u);
}

TEST(Pictures, AMalformedTraceGetsFileLineColumnAndExitOne) {
    std::string path = temp("bad.trace");
    std::ofstream(path) << "{\"event\":\"start\",\"task\":\"T1\"}\n  {not "
                           "json\n{\"event\":\"start\",\"task\":\"T99\"}\n";
    auto r = cli_run({"export", casing, "--format", "svg", "--trace", path});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find(path + ":2:3: error: not a JSON object"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(path + ":3:1: error: the job has no task 'T99'"), std::string::npos)
        << r.err;
    EXPECT_TRUE(r.out.empty());
    EXPECT_EQ(cli_run({"export", casing, "--format", "svg", "--trace", temp("missing")}).code, 2);
}

TEST(Pictures, TheGanttChartHasALanePerActorAndMarksFailuresRecoveriesAndAbsence) {
    std::string path = temp("gantt.svg");
    auto r = cli_run({"simulate", casing, "--level", "1", "--fail", "T4=restorable,non_restorable",
                      "--lose", "R@30", "--join", "R@34", "--gantt", path});
    ASSERT_EQ(r.code, 0) << r.err;
    std::string svg = slurp(path);
    EXPECT_EQ(svg.find("<svg"), 0u);
    EXPECT_NE(svg.find(">H (human)</text>"), std::string::npos);
    EXPECT_NE(svg.find(">R (robot)</text>"), std::string::npos);
    // T4 fails twice, at 9 and 15: two red bars with their crosses, two failure marks
    auto count = [&](const std::string& what) {
        std::size_t n = 0;
        for (auto at = svg.find(what); at != std::string::npos; at = svg.find(what, at + 1))
            ++n;
        return n;
    };
    EXPECT_EQ(count("class=\"bar failed\" data-task=\"T4\""), 2u);
    EXPECT_EQ(count("class=\"mark failure\""), 2u);
    EXPECT_NE(svg.find("restore path for T4"), std::string::npos);
    EXPECT_NE(svg.find("correct path for T4"), std::string::npos);
    EXPECT_GE(count("class=\"bar succeeded recovery\""), 4u); // ask, home, ask, home, fix...
    EXPECT_NE(svg.find("<title>R absent 30-34</title>"), std::string::npos);
    EXPECT_NE(svg.find("T15 (Confirm completion): 36-37, succeeded"), std::string::npos);
    // a run without failures has no failure marks
    auto plain = cli_run({"simulate", casing, "--gantt", path});
    ASSERT_EQ(plain.code, 0);
    EXPECT_EQ(slurp(path).find("class=\"mark failure\""), std::string::npos);
}

// the bars of a Gantt chart: task, from, to, and whether it is on the critical path
struct GanttBar {
    std::string task;
    double from, to;
    bool critical;
};
std::vector<GanttBar> gantt_bars(const std::string& svg) {
    std::vector<GanttBar> bars;
    std::regex bar(
        R"re(<g class="bar [a-z ]*" data-task="([^"]*)"([^>]*)><title>[^<]*\): ([0-9.]+)-([0-9.]+),)re");
    for (std::sregex_iterator it(svg.begin(), svg.end(), bar), end; it != end; ++it)
        bars.push_back({(*it)[1], std::stod((*it)[3]), std::stod((*it)[4]),
                        std::string((*it)[2]).find("data-path=\"critical\"") != std::string::npos});
    return bars;
}

TEST(Pictures, TheGanttChartMarksACriticalPathFromTimeZeroToTheMakespan) {
    for (std::vector<std::string> extra :
         {std::vector<std::string>{}, {"--level", "1", "--fail", "T4=restorable,non_restorable"}}) {
        std::string path = temp("critical.svg");
        std::vector<std::string> args{"simulate", casing, "--gantt", path, "--json"};
        args.insert(args.end(), extra.begin(), extra.end());
        auto r = cli_run(args);
        ASSERT_EQ(r.code, 0) << r.err;
        auto bars = gantt_bars(slurp(path));
        ASSERT_GE(bars.size(), 8u);
        std::vector<GanttBar> path_bars;
        double makespan = 0;
        for (const auto& b : bars) {
            makespan = std::max(makespan, b.to);
            if (b.critical)
                path_bars.push_back(b);
        }
        ASSERT_FALSE(path_bars.empty());
        std::sort(path_bars.begin(), path_bars.end(),
                  [](auto& a, auto& b) { return a.from < b.from; });
        // a chain without gaps: from 0 to the makespan, each bar starting as one before it ends
        EXPECT_EQ(path_bars.front().from, 0);
        EXPECT_EQ(path_bars.back().to, makespan);
        EXPECT_EQ(path_bars.back().task, "T15"); // the final task ends the run
        for (std::size_t i = 1; i < path_bars.size(); ++i)
            EXPECT_EQ(path_bars[i].from, path_bars[i - 1].to) << path_bars[i].task;
        EXPECT_NE(slurp(path).find("critical path (thick outline)"), std::string::npos);
    }
    // two lines: the robot's long A decides the makespan; the human's B and C wait for nothing
    std::string job = temp("two-lines.job"), path = temp("two-lines.svg");
    std::ofstream(job)
        << "job \"two lines\"\nactor H human\nactor R robot\n"
           "task A \"long\" by R duration 5\ntask B \"short\" by H\n"
           "task C \"after b\" by H after B\ntask F \"final\" by H after A & C final\n";
    ASSERT_EQ(cli_run({"simulate", job, "--gantt", path}).code, 0);
    std::string on, off;
    for (const auto& b : gantt_bars(slurp(path)))
        (b.critical ? on : off) += b.task + " ";
    EXPECT_EQ(on, "A F ");
    EXPECT_EQ(off, "B C ");
}

TEST(Pictures, TheGanttChartGrowsWithTheMakespan) {
    // n robot tasks of one unit in a chain: the same shortest bar, a longer run
    auto width_of = [](int n) {
        std::string text = "job \"chain\"\nactor R robot\n";
        for (int i = 0; i < n; ++i)
            text += "task T" + std::to_string(i) + " \"t\" by R" +
                    (i ? " after T" + std::to_string(i - 1) : "") + (i + 1 == n ? " final" : "") +
                    "\n";
        std::string job = temp("chain" + std::to_string(n) + ".job"), path = temp("chain.svg");
        std::ofstream(job) << text;
        auto r = cli_run({"simulate", job, "--gantt", path});
        EXPECT_EQ(r.code, 0) << r.err;
        std::smatch m;
        std::string svg = slurp(path);
        EXPECT_TRUE(std::regex_search(svg, m, std::regex(R"re(<svg [^>]*width="([0-9.]+)")re")))
            << svg.substr(0, 200);
        return m.empty() ? 0.0 : std::stod(m[1]);
    };
    double w5 = width_of(5), w60 = width_of(60), w400 = width_of(400);
    EXPECT_EQ(w5, 960);       // a short run keeps the page width
    EXPECT_GT(w60, w5 * 1.5); // 60 units: about 28 px a unit
    EXPECT_GT(w400, w60);     // and on, up to a cap
    EXPECT_LE(w400, 6120);
}

TEST(Pictures, ALongJobIsLaidOutTopToBottom) {
    std::string small = temp("two-ways.job");
    std::ofstream(small) << "job \"two ways\"\nactor H human\nactor R robot\ntask A \"a\" by R\n"
                            "task B \"b\" by H\ntask F \"f\" by H after A | B final\n";
    auto small_dot = cli_run({"export", small, "--format", "dot"});
    ASSERT_EQ(small_dot.code, 0) << small_dot.err;
    EXPECT_NE(small_dot.out.find("rankdir=LR;"), std::string::npos); // a short chain: left to right
    auto casing_dot = cli_run({"export", casing, "--format", "dot"});
    EXPECT_NE(casing_dot.out.find("rankdir=TB;"),
              std::string::npos); // 15 tasks, a chain of 9 or more
    std::string gearbox = source_path("models/gearbox-assembly.job");
    auto g = cli_run({"export", gearbox, "--format", "dot"});
    ASSERT_EQ(g.code, 0);
    EXPECT_NE(g.out.find("rankdir=TB;"), std::string::npos); // its chain is long: down the page
    auto forced = cli_run({"export", gearbox, "--format", "dot", "--direction", "lr"});
    EXPECT_NE(forced.out.find("rankdir=LR;"), std::string::npos);
    EXPECT_EQ(cli_run({"export", gearbox, "--format", "dot", "--direction", "up"}).code, 2);
    // the picture is no longer a strip: narrower than a wide screen
    auto svg = cli_run({"export", gearbox, "--format", "svg"});
    ASSERT_EQ(svg.code, 0) << svg.err;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(
        svg.out, m, std::regex(R"re(<svg width="([0-9]+)pt" height="([0-9]+)pt")re")));
    EXPECT_LT(std::stod(m[1]), 2000) << m[0];
}

} // namespace

namespace {

// the cells of the scenarios-by-property table, row by row
std::vector<std::string> property_rows(const std::string& html) {
    std::vector<std::string> rows;
    auto table = html.substr(html.find("<table id=\"properties\">"));
    table = table.substr(0, table.find("</table>"));
    std::regex row(
        R"re(<tr><td>[^<]*</td>((<td class="(holds|fails|unknown)">[^<]*</td>)+)</tr>)re");
    for (std::sregex_iterator it(table.begin(), table.end(), row), end; it != end; ++it) {
        std::string cells;
        std::string r = (*it)[1];
        std::regex cell(R"re(class="(holds|fails|unknown)")re");
        for (std::sregex_iterator c(r.begin(), r.end(), cell), e; c != e; ++c)
            cells += (*c)[1] == "holds" ? "+" : (*c)[1] == "fails" ? "x" : "-";
        rows.push_back(cells);
    }
    return rows;
}

TEST(Report, TheHtmlPageSaysWhatEachEngineEstablished) {
    std::string page = temp("explore.html");
    auto r = cli_run({"verify", source_path("models/broken-runtime/failure-then-loss.job"),
                      "--engine", "explore", "--html", page});
    ASSERT_EQ(r.code, 1) << r.err;
    std::string html = slurp(page);
    EXPECT_NE(
        html.find("<div id=\"verdict\" class=\"verdict failed\">verdict: a property fails</div>"),
        std::string::npos);
    // I7 fails in the first scenario (the rest not established); all hold in the second
    EXPECT_EQ(property_rows(html), (std::vector<std::string>{"------x", "+++++++"}));
    EXPECT_NE(html.find("succeeded(T1)"), std::string::npos);
    EXPECT_EQ(html.find("<script"), std::string::npos); // self-contained, nothing to run
    // zoom without a script: links to CSS :target rules around each graph
    for (const char* id : {"job", "cex0"}) {
        EXPECT_NE(html.find(std::string("id=\"") + id + "-z2\""), std::string::npos) << id;
        EXPECT_NE(html.find(std::string("href=\"#") + id + "-z2\">200&nbsp;%</a>"),
                  std::string::npos)
            << id;
    }
    EXPECT_NE(html.find(".z2:target .graph svg { zoom: 2; }"), std::string::npos);
    EXPECT_EQ(html.find("http://"),
              html.find("http://www.w3.org")); // nothing fetched: only SVG's namespace

    // SPIN alone checks one model: where it stopped, nothing else is established
    auto s = cli_run({"verify", source_path("models/broken-runtime/failure-then-loss.job"),
                      "--engine", "spin", "--html", page});
    ASSERT_EQ(s.code, 1) << s.err;
    EXPECT_EQ(property_rows(slurp(page)), (std::vector<std::string>{"------x", "-------"}))
        << s.out;
}

} // namespace
