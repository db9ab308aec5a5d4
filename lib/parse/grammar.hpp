// Declarations shared by the grammar definition and its driver. The grammar is
// instantiated once, in grammar.cpp: Spirit X3 is heavy to compile.
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/spec.hpp>

#include <string>

namespace hrcplan::parse {

/// Thrown by the grammar's own parsers (strings, nesting guard, block depth) for
/// an error they can name better than "expected X". Caught by the driver; never
/// escapes the parse functions.
struct SyntaxError {
    const char* where;
    std::string message;
};

/// What semantic actions need: where the text starts (for positions) and where
/// to report the errors they find (duplicate attributes).
struct ParseState {
    const char* begin;
    const char* end;
    const LineIndex* lines;
    Diagnostics* diagnostics;
    int block_depth = 0;
    bool bom = false;         ///< the text starts with a UTF-8 byte order mark (skipped)
    std::size_t reported = 0; ///< diagnostics of this parse so far
    bool capped = false;      ///< the "too many errors" note is out

    /// Position of the first token at or after `it` (skips blanks and comments).
    [[nodiscard]] SourcePos pos(const char* it) const;
    /// Position of `it` itself (columns on line 1 do not count a byte order mark).
    [[nodiscard]] SourcePos at(const char* it) const;
    /// Counts one more diagnostic; false (after one note) past max_parse_diagnostics.
    bool may_report();
};

/// Diagnostics a parse reports at most (syntax errors are also capped at
/// max_syntax_errors): then one note, so that a file of 200,000 repeated
/// attributes costs neither quadratic time nor megabytes of output.
inline constexpr std::size_t max_parse_diagnostics = 100;

/// Skips blanks, `#` comments and a byte order mark at the very start.
[[nodiscard]] const char* skip_blank(const char* it, const char* end) noexcept;

inline constexpr int max_block_depth = 8;

} // namespace hrcplan::parse
