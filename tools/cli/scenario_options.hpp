// The scenario options shared by simulate, schedule and verify: --level, --without.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/scheduler.hpp>

#include <CLI/CLI.hpp>

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace hrcplan::cli {

struct ScenarioOptions {
    std::vector<std::string> levels;  ///< `N` (every human) or `H=N`
    std::vector<std::string> without; ///< optional actors absent

    void add_to(CLI::App& app);
    /// Every actor present and every human at the top of its levels, then the
    /// options applied. An error names the option that does not fit the job.
    [[nodiscard]] Result<Scenario> scenario(const Job& job) const;
};

/// A command's job file and scenario options, read and checked: on failure the
/// reason is on `err` and `exit` says how to end (usage or failed).
struct JobAndScenario {
    std::optional<Job> job;
    Scenario scenario;
    int exit = 0;
};
JobAndScenario load_job_and_scenario(const std::string& file, const ScenarioOptions& options,
                                     std::ostream& err, std::ostream* json = nullptr);

/// A task of the job, or a name a recovery copy of one would have
/// (`T4.restore1.ask`: task, block kind and copy number, the block's task).
[[nodiscard]] bool names_task_or_copy(const Job& job, std::string_view name);

/// A CLI11 check: a finite number in [lo, hi] (CLI::Range lets NaN through).
CLI::Validator finite_in(double lo, double hi);

/// A CLI11 check: a whole number in [lo, hi], in decimal digits only (CLI11
/// itself reads `0x10` as 16, `0b11` as 3 and `0o7` as 7).
CLI::Validator whole_in(long long lo, long long hi);

/// A CLI11 check: a path that is not empty (`--journal ""` is refused rather than
/// taken as no journal).
CLI::Validator non_empty_path();

/// `3`, `0.5`, `12.25`, `3000000`: a time in thousandths, fixed, without trailing zeros
/// (numbers of 1e15 and beyond: the shortest text that reads back the same).
std::string format_number(double d);

} // namespace hrcplan::cli
