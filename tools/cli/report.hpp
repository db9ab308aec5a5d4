// Shared pieces of the commands' reports.
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/job.hpp>

#include <optional>
#include <string>

namespace hrcplan::cli {

/// A job file after parsing and the static checks.
struct CheckedFile {
    std::string file;
    std::string text;
    Diagnostics diagnostics; ///< in file order
    std::optional<Job> job;  ///< when it parsed and built
};

/// Parses and checks `text` as `file`.
CheckedFile check_text(const std::string& file, std::string text);

/// `FILE: ok: 15 tasks, 2 actors, 4 scenarios, every scenario feasible` or
/// `FILE: 2 errors, 1 warning`.
std::string summary(const CheckedFile& f);

} // namespace hrcplan::cli
