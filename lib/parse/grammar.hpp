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

    /// Position of the first token at or after `it` (skips blanks and comments).
    [[nodiscard]] SourcePos pos(const char* it) const;
};

/// Skips blanks and `#` comments.
[[nodiscard]] const char* skip_blank(const char* it, const char* end) noexcept;

inline constexpr int max_block_depth = 8;

} // namespace hrcplan::parse
