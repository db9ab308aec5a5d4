// What `hrcplan verify` found, as data, and the self-contained HTML page for a
// deployment review (verify --html).
#pragma once

#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/failure_sets.hpp>
#include <hrcplan/verify/pictures.hpp>
#include <hrcplan/verify/spin.hpp>
#include <hrcplan/verify/verify_job.hpp>

#include <map>

#include <optional>
#include <string>
#include <vector>

namespace hrcplan::cli {

/// What the page says besides the report: where the job came from, how verify ran.
struct VerifyPage {
    std::string file;
    std::string sha256;  ///< of the job file's text
    std::string options; ///< the options verify ran with, as flags
    bool strict = false;
    std::string verdict; ///< the text line's words
};

/// One HTML page, with its CSS and pictures inline (no network, no script
/// needed to read it): the verdict, the job's graph, a table of scenarios by
/// engine with figures, a table of scenarios by property, SPIN's figures, each
/// counterexample as a timeline with the graph coloured by it, and the single
/// points of failure.
std::string verify_html(const Job& job, const verify::VerifyReport& report, const VerifyPage& page);

/// What happened to each task when `events` are observed one by one from the
/// start of `scenario`, through the core itself (so starts, discards, abandonments
/// and recovery copies are the core's, not guessed from a log). `end`: how the run
/// ended ("the final task is done", "blocked: ...") or why an event did not fit.
std::map<std::string, verify::TaskMark> marks_from_events(const Job& job, const Scenario& scenario,
                                                          int max_failures,
                                                          const std::vector<Event>& events,
                                                          std::optional<std::string>& end);

} // namespace hrcplan::cli
