// hrcplan verify's reports from verify::VerifyReport: the text on standard
// output, and --json.
#pragma once

#include <hrcplan/verify/verify_job.hpp>

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <string>

namespace hrcplan::cli {

/// The verdict line's words: what the report established, with whether the
/// engines agree, and the hash-compaction bound.
std::string verdict_words(const verify::VerifyReport& r, const verify::VerifyOptions& o);

/// --json: {job, spin, static_errors, max_failures, holds, complete, engines_agree,
/// scenarios, single_points_of_failure, failure_sets, failure_sets_complete,
/// findings, verdict}; counterexamples' and failure sets' events as `hrcplan run`
/// reads them ({"event":"succeeded","task":"T3"}). `file`: the job file's name in
/// the findings.
nlohmann::json report_json(const Job& job, const verify::VerifyReport& r, const std::string& file);

/// The text report: the table of scenarios by engine, SPIN's line, every
/// counterexample replayed in the core, the single points of failure, the
/// minimal failure sets, and the verdict line (`verdict`).
void report_text(std::ostream& out, const Job& job, const verify::VerifyReport& r,
                 const verify::VerifyOptions& o, const std::string& verdict);

} // namespace hrcplan::cli
