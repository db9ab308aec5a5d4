// The package (issue 13, 4): one version, from CMake's project(), in
// hrcplan/version.hpp and in `hrcplan --version`.
#include "test_util.hpp"

#include "cli/commands.hpp"

#include <hrcplan/version.hpp>

#include <regex>

using namespace hrcplan::testing;

namespace {

TEST(Package, TheVersionIsWrittenOnce) {
    EXPECT_TRUE(std::regex_match(HRCPLAN_VERSION, std::regex(R"([0-9]+\.[0-9]+\.[0-9]+)")));
    EXPECT_EQ(std::string(HRCPLAN_VERSION), std::to_string(HRCPLAN_VERSION_MAJOR) + "." +
                                                std::to_string(HRCPLAN_VERSION_MINOR) + "." +
                                                std::to_string(HRCPLAN_VERSION_PATCH));
    std::ostringstream out, err;
    EXPECT_EQ(hrcplan::cli::run({"--version"}, out, err), 0);
    EXPECT_EQ(out.str(), std::string("hrcplan ") + HRCPLAN_VERSION + "\n");
    // and CMake's project() is where it comes from
    std::smatch m;
    std::string cmake = slurp(source_path("CMakeLists.txt"));
    ASSERT_TRUE(std::regex_search(cmake, m, std::regex(R"(project\(hrcplan VERSION ([0-9.]+))")));
    EXPECT_EQ(m[1], HRCPLAN_VERSION);
}

TEST(Package, HasALicence) {
    EXPECT_NE(slurp(source_path("LICENSE")).find("MIT License"), std::string::npos);
}

} // namespace
