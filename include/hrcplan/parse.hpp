// Reading job text (the language of docs/language.md; its grammar:
// docs/language.md#grammar-ebnf) with Boost.Spirit X3.
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/job.hpp>
#include <hrcplan/spec.hpp>

#include <optional>
#include <string_view>

namespace hrcplan {

/// Syntax errors stop after this many; a file that is not a job file would
/// otherwise print one error per line.
inline constexpr std::size_t max_syntax_errors = 20;

struct ParseResult {
    std::optional<Job> job; ///< set when there is no error
    Diagnostics diagnostics;
};

/// Parses and validates job text: every syntax error (recovering at the next
/// `task` or `actor`), then, when the syntax is clean, every rule of build_job.
/// Never throws on bad input and never recurses without bound. O(n).
[[nodiscard]] ParseResult parse_job(std::string_view text);

/// Syntax only: the spec as written, positions filled in. nullopt on any error.
[[nodiscard]] std::optional<JobSpec> parse_job_spec(std::string_view text,
                                                    Diagnostics& diagnostics);

/// One precedence formula, e.g. `(T3 & T4) | T5`; positions relative to `text`.
[[nodiscard]] std::optional<FormulaSpec> parse_formula(std::string_view text,
                                                       Diagnostics& diagnostics);

} // namespace hrcplan
