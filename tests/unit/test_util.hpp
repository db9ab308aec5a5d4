#pragma once

#include <hrcplan/parse.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace hrcplan::testing {

inline std::string source_path(const std::string& rel) {
    return std::string(HRCPLAN_SOURCE_DIR) + "/" + rel;
}

// The .job files of a directory of the source tree, by name: absolute paths.
inline std::vector<std::string> jobs_in(const std::string& dir) {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(source_path(dir)))
        if (e.path().extension() == ".job")
            out.push_back(e.path().string());
    std::sort(out.begin(), out.end());
    return out;
}

inline std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// Parses text that must be valid.
inline Job parse_ok(std::string_view text) {
    auto r = parse_job(text);
    EXPECT_TRUE(r.job.has_value()) << render(r.diagnostics, "<test>", text);
    return r.job ? *r.job : Job{};
}

/// The codes of the diagnostics, in order.
inline std::vector<std::string> codes(const Diagnostics& d) {
    std::vector<std::string> out;
    for (const auto& x : d.items())
        out.push_back(x.code);
    return out;
}

} // namespace hrcplan::testing
