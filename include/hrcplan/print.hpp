// The canonical printer: the job language back from a job value, so that
// parse_job(print(job)).job == job for every job.
#pragma once

#include <hrcplan/job.hpp>

#include <string>

namespace hrcplan {

/// Canonical text: header, actors, tasks in definition order, attributes in the
/// order after, level, duration, uses, retries, final; defaults left out;
/// `&` inside `|` bracketed, for reading. O(size of the job).
[[nodiscard]] std::string print(const Job& job);

/// A formula in the job's words, e.g. `(T3 & T4) | T5`. Template tasks' refs
/// print as their local ids.
[[nodiscard]] std::string print_formula(const Job& job, FormulaView f);

/// A spec formula as written.
[[nodiscard]] std::string print_formula(const FormulaSpec& f);

/// `"text"` with `\"` and `\\` escaped.
[[nodiscard]] std::string quote(std::string_view text);

} // namespace hrcplan
