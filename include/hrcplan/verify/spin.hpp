// The Promela export of a job and the SPIN runner
// (docs/semantics.md#16-the-promela-export-in-brief): the job as tables, the core's scheduler with
// its tie-breaks, the recovery paths present from the start and activated by failures, and an
// environment that chooses each running task's outcome within the bound K.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/scenario.hpp>
#include <hrcplan/verify/explore.hpp>

#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <string>

namespace hrcplan::verify {

struct PromelaOptions {
    int max_failures = 2;
    bool actor_loss = true;
    /// One scenario (fixed in the model), or every scenario of the declared
    /// space, chosen nondeterministically at the start.
    std::optional<Scenario> scenario;
    std::vector<Scenario> scenarios; ///< when set (and no `scenario`): exactly these
};

/// Why a job cannot be exported (a construct the Promela model does not cover),
/// or nullopt.
[[nodiscard]] std::optional<std::string> promela_unsupported(const Job& job, int max_failures);

/// The self-contained model: tables, scheduler, environment, assertions for
/// I1, I3, I4, I5 and LTL formulas for I2, I6, I7.
[[nodiscard]] std::string export_promela(const Job& job, const PromelaOptions& options = {});

struct SpinOptions {
    int max_failures = 2;
    bool actor_loss = true;
    std::string work_dir;        ///< empty: a fresh temporary directory, removed afterwards
    unsigned max_depth = 100000; ///< pan -m
    unsigned memory_mb = 4096;   ///< -DMEMLIM
    bool liveness = true;        ///< also the acceptance-cycle search for I6/I7 (-a -f)
    bool optimize =
        true; ///< cc -O1 up to 20 tasks, -O2 beyond (measured in verify_bench); else -O0
    /// How pan stores states: -DCOLLAPSE (exact, the default), -DHC4 (hash
    /// compaction: a state may be missed, with a small probability), or -DBITSTATE
    /// (a few bits a state: coverage is not exhaustive, so "holds" is reported
    /// incomplete).
    enum class Storage { collapse, hash_compact, bitstate } storage = Storage::collapse;
    /// spin, cc and pan are killed at this moment, and the result is incomplete;
    /// max(): no bound (verify's --max-time).
    std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
    /// What the deadline is, in the notes of a search it stopped.
    std::string deadline_name = "the time bound (--max-time)";
    /// Fault injection for the verifier's own tests (issue 32): rewrites the
    /// exported model before SPIN reads it. Empty in every real run.
    std::function<void(std::string& model)> rewrite_model;
};

struct SpinResult {
    bool holds = true;
    bool complete = true;   ///< false: depth too small, memory out, or a tool failed
    std::size_t states = 0; ///< stored, safety search
    std::size_t matched = 0;
    std::size_t transitions = 0;
    std::size_t depth = 0;
    double seconds = 0; ///< both searches, compile excluded
    double compile_seconds = 0;
    std::size_t memory_bytes = 0;
    std::string note;                             ///< what went wrong, in SPIN's words
    std::optional<Counterexample> counterexample; ///< from the trail, as core events
    std::string failed_search; ///< which search found it: safety, or the LTL formula's name
};

/// nullopt when spin and a C compiler are on PATH; else what is missing.
[[nodiscard]] std::optional<std::string> spin_missing();

/// One model for the given scenarios (every scenario of the space when empty),
/// the environment choosing among them: spin -a, cc pan.c, the safety search
/// (assertions I1-I5, I7), then one liveness search with weak fairness per LTL
/// formula; parses pan's reports and turns a trail into core events. The states
/// stored are the explorer's states of every scenario plus the initial one.
[[nodiscard]] SpinResult spin_verify(const Job& job, const std::vector<Scenario>& scenarios,
                                     const SpinOptions& options = {});

} // namespace hrcplan::verify
