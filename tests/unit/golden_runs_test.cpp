// The paper's experiments as golden runs: tests/golden/runs.txt lists
// `NAME: ARGS` for `hrcplan simulate ARGS`; NAME.out is the expected output.
// HRCPLAN_UPDATE_GOLDEN=1 rewrites the .out files (review the diff).
#include "test_util.hpp"

#include "cli/commands.hpp"

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <sstream>

using namespace hrcplan;
using namespace hrcplan::testing;

namespace {

struct GoldenRun {
    std::string name;
    std::vector<std::string> args;
};

std::vector<GoldenRun> runs() {
    std::vector<GoldenRun> out;
    std::istringstream in(slurp(source_path("tests/golden/runs.txt")));
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#')
            continue;
        auto colon = line.find(':');
        GoldenRun r{line.substr(0, colon), {"simulate"}};
        std::istringstream words(line.substr(colon + 1));
        std::string w;
        bool first = true;
        while (words >> w) {
            r.args.push_back(first ? source_path(w) : w);
            first = false;
        }
        out.push_back(std::move(r));
    }
    return out;
}

TEST(GoldenRuns, TheExperimentsPrintThePinnedRuns) {
    auto all = runs();
    ASSERT_GE(all.size(), 6u);
    for (const auto& r : all) {
        std::ostringstream out, err;
        int code = cli::run(r.args, out, err);
        EXPECT_EQ(code, 0) << r.name << ": " << err.str();
        std::string path = source_path("tests/golden/" + r.name + ".out");
        if (std::getenv("HRCPLAN_UPDATE_GOLDEN")) {
            std::ofstream(path, std::ios::binary) << out.str();
            continue;
        }
        EXPECT_EQ(out.str(), slurp(path)) << r.name;
    }
}

TEST(GoldenRuns, JsonIsOneObjectPerEventThenASummary) {
    for (const auto& r : runs()) {
        auto args = r.args;
        args.push_back("--json");
        std::ostringstream out, err;
        ASSERT_EQ(cli::run(args, out, err), 0) << r.name;
        std::istringstream lines(out.str());
        std::string line;
        std::vector<nlohmann::json> objects;
        while (std::getline(lines, line))
            objects.push_back(nlohmann::json::parse(line));
        ASSERT_GE(objects.size(), 2u);
        for (std::size_t i = 0; i + 1 < objects.size(); ++i) {
            EXPECT_TRUE(objects[i].contains("event"));
            EXPECT_TRUE(objects[i].contains("time"));
            std::string kind = objects[i]["event"];
            if (kind == "start" || kind == "succeeded" || kind == "failed")
                EXPECT_TRUE(objects[i].contains("task") && objects[i].contains("actor"))
                    << objects[i].dump();
        }
        EXPECT_EQ(objects[objects.size() - 2]["event"], "finished");
        EXPECT_EQ(objects.back()["event"], "summary");
        EXPECT_EQ(objects.back()["finished"], true);
    }
}

} // namespace
