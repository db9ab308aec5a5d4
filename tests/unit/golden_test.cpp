// Golden diagnostics: each NAME.job beside NAME.expect, the exact output of
// `hrcplan check NAME.job` run from the source root. HRCPLAN_UPDATE_GOLDEN=1
// rewrites the .expect files (review the diff before committing).
#include "test_util.hpp"

#include "cli/commands.hpp"
#include "cli/report.hpp"

#include <hrcplan/diagnostics.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>

using namespace hrcplan;
using namespace hrcplan::testing;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> relative_jobs_in(const std::string& dir) {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(source_path(dir)))
        if (e.path().extension() == ".job")
            out.push_back(dir + "/" + e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
}

void check_golden(const std::string& rel, int expected_exit) {
    std::string text = slurp(source_path(rel));
    cli::CheckedFile f = cli::check_text(rel, text);
    std::string actual = render(f.diagnostics, rel, f.text) + cli::summary(f) + "\n";
    std::string expect_path = source_path(rel.substr(0, rel.size() - 4) + ".expect");
    if (std::getenv("HRCPLAN_UPDATE_GOLDEN")) {
        std::ofstream(expect_path, std::ios::binary) << actual;
        return;
    }
    ASSERT_TRUE(fs::exists(expect_path)) << "missing " << expect_path;
    EXPECT_EQ(actual, slurp(expect_path)) << rel;
    EXPECT_EQ(f.diagnostics.has_errors() ? 1 : 0, expected_exit) << rel;
}

TEST(Golden, BrokenModelsGiveTheirExactDiagnosticsAndFail) {
    auto files = relative_jobs_in("models/broken");
    ASSERT_GE(files.size(), 20u);
    for (const auto& f : files)
        check_golden(f, 1);
}

TEST(Golden, ParseCases) {
    auto files = relative_jobs_in("tests/parse");
    ASSERT_GE(files.size(), 5u);
    for (const auto& f : files) {
        bool warnings_only = f.find("warn") != std::string::npos;
        check_golden(f, warnings_only ? 0 : 1);
    }
}

TEST(Golden, EveryErrorClassHasABrokenModel) {
    std::set<std::string> seen;
    for (const auto& rel : relative_jobs_in("models/broken")) {
        cli::CheckedFile f = cli::check_text(rel, slurp(source_path(rel)));
        ASSERT_TRUE(f.diagnostics.has_errors()) << rel;
        for (const auto& d : f.diagnostics.items())
            if (d.severity == Severity::error)
                seen.insert(d.code);
    }
    for (const char* code :
         {"syntax", "duplicate-attribute", "unknown-task", "duplicate-id", "duplicate-actor",
          "no-final", "several-finals", "cycle", "undeclared-actor", "level-range", "bad-levels",
          "recovery-ref", "final-in-block", "empty-recovery", "infeasible-scenario",
          "recovery-inadmissible", "bad-duration"})
        EXPECT_EQ(seen.count(code), 1u) << "no broken model shows " << code;
}

} // namespace
