// The command line in process, for tests: exit code, standard output and error.
#pragma once

#include "cli/commands.hpp"

#include <sstream>
#include <string>
#include <vector>

namespace hrcplan::testing {

struct CliRun {
    int code;
    std::string out, err;
};

inline CliRun cli_run(std::vector<std::string> args) {
    std::ostringstream out, err;
    int code = cli::run(args, out, err);
    return {code, out.str(), err.str()};
}

/// A chain T0 (by R) -> T1 -> ... -> T(n-1) -> F (by H), R optional when asked.
inline std::string chain_job(int n, bool optional_robot) {
    std::string text = std::string("job \"chain\"\nactor H human\nactor R robot") +
                       (optional_robot ? " optional" : "") + "\ntask T0 \"t\" by R\n";
    for (int i = 1; i < n; ++i)
        text += "task T" + std::to_string(i) + " \"t\" by H after T" + std::to_string(i - 1) + "\n";
    return text + "task F \"f\" by H after T" + std::to_string(n - 1) + " final\n";
}

} // namespace hrcplan::testing
