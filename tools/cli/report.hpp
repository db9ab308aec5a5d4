// Shared pieces of the commands' reports.
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/job.hpp>

#include <iosfwd>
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

/// Diagnostics in file order (line, column); those without a position last.
Diagnostics in_file_order(Diagnostics diagnostics);

/// Parses and checks `text` as `file`.
CheckedFile check_text(const std::string& file, std::string text);

/// A job file read and parsed for a command that needs a valid job: on failure
/// the diagnostics (or why it cannot be read) are on `err` and `exit` says how to
/// end (usage for an unreadable file, failed for an invalid job). With `json` (a
/// command's --json), an invalid job's diagnostics also go there, as one line:
/// {"file", "diagnostics": [check --json's objects], "verdict": "failed"}.
struct LoadedJob {
    std::optional<Job> job;
    std::string text;
    int exit = 0;
};
LoadedJob load_job(const std::string& file, std::ostream& err, std::ostream* json = nullptr);

/// `FILE: ok: 15 tasks, 2 actors, 4 scenarios, every scenario feasible` or
/// `FILE: 2 errors, 1 warning`.
std::string summary(const CheckedFile& f);

} // namespace hrcplan::cli
