// verify's findings as diagnostics, each at the definition of the task it is
// about: `file:line:column: error|warning: ...` on standard error, as check's.
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/job.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/failure_sets.hpp>

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace hrcplan::cli {

/// The job task a counterexample is about: the task of its last failure (a
/// recovery copy `T4.restore1.ask` counts for T4), else the first task its
/// message names, else the final task.
TaskId counterexample_task(const Job& job, const verify::Counterexample& c);

/// The job task a name (`T4`, `T4.restore1.ask`) stands for, if any.
std::optional<TaskId> job_task(const Job& job, std::string_view name);

/// Diagnostics as check --json writes them: file, line, column, severity, code, message.
nlohmann::json diagnostics_json(const Diagnostics& ds, const std::string& file);

struct VerifyFindings {
    const Job* job = nullptr;
    bool strict = false;
    Diagnostics diagnostics;

    /// `I3 (...) fails in scenario S (explore): MESSAGE`, an error at the task.
    void counterexample(const std::string& engine, const Scenario& s, const verify::Counterexample& c);
    /// `T4 is a single point of failure in scenario S: WHY`: a warning, an error under --strict.
    void single_point(const verify::SinglePoint& p);
    /// `{T4 fails, R lost} blocks the job in scenario S: WHY` at its first task.
    void failure_set(const Scenario& s, const verify::FailureSet& set);
};

} // namespace hrcplan::cli
