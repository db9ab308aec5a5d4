// replay's trace reader: `simulate --json` lines or plain START END ACTOR TASK
// lines, read against a job. Declared here for the fuzzer and the tests.
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/verify/replay.hpp>

#include <optional>
#include <string>
#include <vector>

namespace hrcplan::cli {

struct ReadTrace {
    std::vector<verify::TraceEntry> entries;
    std::optional<Scenario> scenario; ///< from a `scenario` line of simulate --json
    Diagnostics diagnostics;
};

/// The trace's entries, or its errors (at most 20) as diagnostics.
ReadTrace read_trace(const Job& job, const std::string& text);

} // namespace hrcplan::cli
