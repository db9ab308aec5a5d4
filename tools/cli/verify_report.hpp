// What `hrcplan verify` found, as data, and the self-contained HTML page for a
// deployment review (verify --html).
#pragma once

#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/failure_sets.hpp>
#include <hrcplan/verify/pictures.hpp>
#include <hrcplan/verify/spin.hpp>

#include <optional>
#include <string>
#include <vector>

namespace hrcplan::cli {

struct EngineRun {
    std::string engine;
    bool complete = true;
    bool holds = true;
    std::size_t states = 0;
    double seconds = 0;
    std::size_t memory = 0;
    std::optional<verify::Counterexample> cex;
    std::string note; ///< e.g. SPIN's own words on an incomplete search
    // the explorer's figures
    std::size_t transitions = 0;
    std::size_t stored_bytes = 0;        ///< visited set and trace
    std::vector<std::string> reductions; ///< "symmetry", "hash-compaction"
    double omission_probability = 0;
    unsigned threads = 1;
    int processes = 1; ///< verify --mpi: the processes that shared the search
};

struct ScenarioRow {
    Scenario scenario;
    std::vector<EngineRun> runs;
};

struct VerifyReport {
    std::string file;
    std::string sha256;  ///< of the job file's text
    std::string options; ///< the options verify ran with, as flags
    int max_failures = 2;
    bool actor_loss = true;
    bool strict = false;
    std::size_t static_errors = 0;
    std::vector<ScenarioRow> rows;
    std::optional<verify::SpinResult> spin;
    std::size_t explored = 0; ///< the explorer's states over every scenario
    bool states_agree = true;
    bool disagree = false;
    bool all_hold = true, all_complete = true, verdict_ok = true;
    std::vector<verify::SinglePoint> single_points;
    std::vector<verify::FailureSetsResult> failure_sets; ///< per scenario
    std::string verdict; ///< the text line's words
};

/// One HTML page, with its CSS and pictures inline (no network, no script
/// needed to read it): the verdict, the job's graph, a table of scenarios by
/// engine with figures, a table of scenarios by property, SPIN's figures, each
/// counterexample as a timeline with the graph coloured by it, and the single
/// points of failure.
std::string verify_html(const Job& job, const VerifyReport& report);

/// What happened to each task when `events` are observed one by one from the
/// start of `scenario`, through the core itself (so starts, discards, abandonments
/// and recovery copies are the core's, not guessed from a log). `end`: how the run
/// ended ("the final task is done", "blocked: ...") or why an event did not fit.
std::map<std::string, verify::TaskMark> marks_from_events(const Job& job, const Scenario& scenario,
                                                          int max_failures, const std::vector<Event>& events,
                                                          std::optional<std::string>& end);

} // namespace hrcplan::cli
