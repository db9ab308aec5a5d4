// verify --html and the SVG pictures, rendered by a real browser: Debian's
// Chromium, headless. The DOM it builds is checked for the report's content, and
// its screenshot (decoded with libpng) for the colours that carry the meaning:
// the verdict banner, the graph's task boxes, a counterexample's failed task.
#include "../unit/test_util.hpp"

#include <png.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sys/wait.h>

using namespace hrcplan::testing;
namespace fs = std::filesystem;

namespace {

fs::path work_dir() {
    static fs::path d = [] {
        auto p = fs::temp_directory_path() / ("hrcplan-browser-" + std::to_string(::getpid()));
        fs::create_directories(p);
        return p;
    }();
    return d;
}

// runs a shell command; its standard output, and the exit status in `rc`
std::string sh(const std::string& cmd, int& rc) {
    std::string out;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) {
        rc = -1;
        return out;
    }
    char buf[4096];
    std::size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0)
        out.append(buf, n);
    int status = pclose(p);
    rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return out;
}

std::string hrcplan(const std::string& args, int& rc) {
    return sh(std::string(HRCPLAN_BINARY) + " " + args, rc);
}

std::string chromium(const std::string& flags, const fs::path& page, int& rc) {
    return sh("timeout 120 chromium --headless --no-sandbox --disable-gpu --hide-scrollbars "
              "--user-data-dir=" +
                  (work_dir() / "profile").string() + " " + flags + " file://" + page.string() +
                  " 2>/dev/null",
              rc);
}

struct Image {
    unsigned width = 0, height = 0;
    std::vector<unsigned char> rgba;
    // pixels within `tol` of the colour
    std::size_t count(unsigned rgb, int tol = 6) const {
        int r = (rgb >> 16) & 255, g = (rgb >> 8) & 255, b = rgb & 255;
        std::size_t n = 0;
        for (std::size_t i = 0; i + 3 < rgba.size(); i += 4)
            n += std::abs(rgba[i] - r) <= tol && std::abs(rgba[i + 1] - g) <= tol &&
                 std::abs(rgba[i + 2] - b) <= tol;
        return n;
    }
};

Image read_png(const fs::path& path) {
    Image img;
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&png, path.c_str()))
        return img;
    png.format = PNG_FORMAT_RGBA;
    img.rgba.resize(PNG_IMAGE_SIZE(png));
    if (!png_image_finish_read(&png, nullptr, img.rgba.data(), 0, nullptr)) {
        img.rgba.clear();
        return img;
    }
    img.width = png.width;
    img.height = png.height;
    return img;
}

Image screenshot(const fs::path& page, const std::string& name, int width, int height) {
    fs::path shot = work_dir() / name;
    fs::remove(shot);
    int rc = 0;
    chromium("--screenshot=" + shot.string() + " --window-size=" + std::to_string(width) + "," +
                 std::to_string(height),
             page, rc);
    EXPECT_EQ(rc, 0) << "chromium --screenshot failed";
    Image img = read_png(shot);
    EXPECT_EQ(img.width, static_cast<unsigned>(width));
    EXPECT_EQ(img.height, static_cast<unsigned>(height));
    return img;
}

std::size_t occurrences(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
        ++n;
    return n;
}

TEST(Browser, TheVerificationReportOfAJobThatHoldsRenders) {
    fs::path page = work_dir() / "casing.html";
    int rc = 0;
    hrcplan("verify " + source_path("models/casing-assembly.job") + " --html " + page.string(), rc);
    ASSERT_EQ(rc, 0);
    std::string dom = chromium("--dump-dom", page, rc);
    ASSERT_EQ(rc, 0);
    EXPECT_NE(dom.find("verdict: all properties hold in every scenario (explore and SPIN agree)"),
              std::string::npos);
    // the graph, as inline SVG that the browser parsed, with every task
    std::smatch graph;
    ASSERT_TRUE(std::regex_search(
        dom, graph, std::regex(R"(<div class="graph" id="job-graph"><svg[\s\S]*?</svg>)")));
    for (const char* t : {"T1", "T4", "T15", "T4.restore.ask"})
        EXPECT_NE(graph.str().find(std::string("<title>") + t + "</title>"), std::string::npos)
            << t;
    // four scenarios, by engine and by property, each property holding
    std::smatch table;
    ASSERT_TRUE(
        std::regex_search(dom, table, std::regex(R"(<table id="properties">[\s\S]*?</table>)")));
    EXPECT_EQ(occurrences(table.str(), "<td class=\"holds\">"), 4u * 7u);
    ASSERT_TRUE(
        std::regex_search(dom, table, std::regex(R"(<table id="engines">[\s\S]*?</table>)")));
    EXPECT_EQ(occurrences(table.str(), "all hold"), 4u);
    EXPECT_NE(dom.find("<table id=\"spin\">"), std::string::npos);
    EXPECT_NE(dom.find("(the environment picks the scenario)"), std::string::npos);
    EXPECT_NE(dom.find("id=\"no-counterexample\""), std::string::npos);

    Image img = screenshot(page, "casing.png", 1400, 1000);
    EXPECT_GT(img.count(0x2e7d32), 20000u) << "no green verdict banner";
    EXPECT_EQ(img.count(0xc62828), 0u) << "red where all holds";
    EXPECT_GT(img.count(0xdbe9ff), 2000u) << "no human task boxes drawn";
    EXPECT_GT(img.count(0xffe3c2), 1000u) << "no robot task boxes drawn";
}

TEST(Browser, TheReportNamesVersionHashAndMarksTheSinglePointsOfFailure) {
    // T0 by R, nothing recovers it: a single point of failure
    fs::path job = work_dir() / "spof.job";
    std::ofstream(job) << "job \"chain\"\nactor H human\nactor R robot\ntask T0 \"t\" by R\n"
                          "task F \"f\" by H after T0 final\n";
    fs::path page = work_dir() / "spof.html";
    int rc = 0;
    hrcplan("verify " + job.string() + " --engine explore --no-progress --html " + page.string(),
            rc);
    ASSERT_EQ(rc, 0);
    std::string version = hrcplan("--version", rc);
    version = version.substr(std::string("hrcplan ").size(),
                             version.find('\n') - std::string("hrcplan ").size());
    std::string sha = sh("sha256sum " + job.string(), rc).substr(0, 64);
    std::string dom = chromium("--dump-dom", page, rc);
    ASSERT_EQ(rc, 0);
    EXPECT_NE(dom.find("<td id=\"version\">" + version + "</td>"), std::string::npos) << version;
    EXPECT_NE(dom.find("<td id=\"sha256\"><code>" + sha + "</code></td>"), std::string::npos)
        << sha;
    EXPECT_NE(dom.find("<td id=\"options\"><code>--engine explore --max-failures 2</code></td>"),
              std::string::npos);
    EXPECT_NE(dom.find("<span id=\"task-count\">2 tasks</span>"), std::string::npos);
    std::smatch graph;
    ASSERT_TRUE(std::regex_search(
        dom, graph, std::regex(R"(<div class="graph" id="job-graph"><svg[\s\S]*?</svg>)")));
    EXPECT_NE(graph.str().find("class=\"node spof\""), std::string::npos);
    EXPECT_NE(graph.str().find("single point of failure"), std::string::npos);
    Image img = screenshot(page, "spof.png", 1400, 1000);
    EXPECT_GT(img.count(0x8e24aa), 100u) << "the single point of failure is not marked";
}

TEST(Browser, TheReportMarksFailureSetsAndZoomsItsGraphWithoutAScript) {
    // F alone is a single point of failure; A and B fail together (failure set 2)
    fs::path job = work_dir() / "two-ways.job";
    std::ofstream(job) << "job \"two ways\"\nactor H human\nactor R robot\ntask A \"a\" by R\n"
                          "task B \"b\" by H\ntask F \"f\" by H after A | B final\n";
    fs::path page = work_dir() / "two-ways.html";
    int rc = 0;
    hrcplan("verify " + job.string() + " --engine explore --no-progress --html " + page.string(),
            rc);
    ASSERT_EQ(rc, 0);
    std::string dom = chromium("--dump-dom", page, rc);
    ASSERT_EQ(rc, 0);
    std::smatch graph;
    ASSERT_TRUE(std::regex_search(
        dom, graph, std::regex(R"(<div class="graph" id="job-graph"><svg[\s\S]*?</svg>)")));
    EXPECT_EQ(occurrences(graph.str(), "class=\"node failure-set\""), 2u); // A and B
    EXPECT_EQ(occurrences(graph.str(), "class=\"node spof\""), 1u);        // F
    EXPECT_NE(graph.str().find("failure set 2"), std::string::npos);
    EXPECT_NE(dom.find("<tr id=\"failure-set-2\">"), std::string::npos);
    EXPECT_EQ(dom.find("<script"), std::string::npos);
    // the failure sets' orange border is drawn
    Image plain = screenshot(page, "two-ways.png", 1400, 1000);
    EXPECT_GT(plain.count(0xef6c00), 100u) << "the failure sets' tasks are not marked";
    // #job-z2 selects the CSS zoom: the same boxes take about four times the pixels
    fs::path zoomed = work_dir() / "two-ways-z2.png";
    fs::remove(zoomed);
    sh("timeout 120 chromium --headless --no-sandbox --disable-gpu --hide-scrollbars "
       "--user-data-dir=" +
           (work_dir() / "profile").string() + " --screenshot=" + zoomed.string() +
           " --window-size=1400,1000 'file://" + page.string() + "#job-z2' 2>/dev/null",
       rc);
    ASSERT_EQ(rc, 0);
    Image big = read_png(zoomed);
    ASSERT_EQ(big.width, 1400u);
    EXPECT_GT(big.count(0xdbe9ff), 2 * plain.count(0xdbe9ff)) << plain.count(0xdbe9ff);
    EXPECT_GT(big.count(0xffe3c2), 2 * plain.count(0xffe3c2)) << plain.count(0xffe3c2);
}

TEST(Browser, ACounterexampleIsATimelineAndAGraphColouredByIt) {
    fs::path page = work_dir() / "broken.html";
    int rc = 0;
    hrcplan("verify " + source_path("models/broken-runtime/failure-then-loss.job") +
                " --engine explore --html " + page.string(),
            rc);
    ASSERT_EQ(rc, 1);
    std::string dom = chromium("--dump-dom", page, rc);
    ASSERT_EQ(rc, 0);
    EXPECT_NE(dom.find("verdict: a property fails"), std::string::npos);
    std::smatch cex;
    ASSERT_TRUE(
        std::regex_search(dom, cex, std::regex(R"(<div class="cex" id="cex0">[\s\S]*?</ol>)")));
    const std::string& c = cex.str();
    EXPECT_NE(c.find("I7"), std::string::npos);
    auto s1 = c.find("succeeded(T1)"), s2 = c.find("failed(T2, non_restorable)"),
         s3 = c.find("actor_lost(R)");
    ASSERT_NE(s1, std::string::npos);
    ASSERT_NE(s2, std::string::npos);
    ASSERT_NE(s3, std::string::npos);
    EXPECT_LT(s1, s2);
    EXPECT_LT(s2, s3);
    EXPECT_NE(c.find("blocked: final task T4 cannot be reached"), std::string::npos);
    std::smatch table;
    ASSERT_TRUE(
        std::regex_search(dom, table, std::regex(R"(<table id="properties">[\s\S]*?</table>)")));
    EXPECT_EQ(occurrences(table.str(), "<td class=\"fails\">"), 1u);
    EXPECT_NE(dom.find("<table id=\"spof\">"), std::string::npos);

    // tall enough for the counterexample graph below the provenance table and the job graph
    Image img = screenshot(page, "broken.png", 1400, 2600);
    EXPECT_GT(img.count(0xc62828), 20000u) << "no red verdict banner";
    EXPECT_EQ(img.count(0x2e7d32), 0u);
    EXPECT_GT(img.count(0xf4a3a3), 1000u) << "the counterexample's failed task is not drawn red";
}

TEST(Browser, TheSvgPicturesRender) {
    int rc = 0;
    fs::path graph = work_dir() / "graph.svg", gantt = work_dir() / "gantt.svg",
             trace = work_dir() / "t.jsonl";
    hrcplan("simulate " + source_path("models/casing-assembly.job") +
                " --level 1 --fail T4=restorable,non_restorable --lose R@30 --join R@34 --json "
                "--gantt " +
                gantt.string() + " > " + trace.string(),
            rc);
    ASSERT_EQ(rc, 0);
    hrcplan("export " + source_path("models/casing-assembly.job") + " --format svg --trace " +
                trace.string() + " -o " + graph.string(),
            rc);
    ASSERT_EQ(rc, 0);
    Image g = screenshot(graph, "graph.png", 1900, 500);
    EXPECT_GT(g.count(0xb7e4c7), 5000u) << "done tasks";
    EXPECT_GT(g.count(0xf4a3a3), 1000u) << "the failed task";
    EXPECT_GT(g.count(0xe0e0e0), 2000u) << "discarded tasks";
    Image c = screenshot(gantt, "gantt.png", 960, 300);
    EXPECT_GT(c.count(0x81c784), 3000u) << "succeeded bars";
    EXPECT_GT(c.count(0xe57373), 1000u) << "failed bars";
    EXPECT_GT(c.count(0x7fa7e0), 1000u) << "recovery bars";
}

} // namespace
