// Diagnostics: what the parser, the builder and the checks report about a job.
//
// A diagnostic is a plain value: severity, a stable code (for tools and --json),
// a message in the job's terms and, when the job came from text, the position of
// the offending token. Rendering to `file:line:column: error: message` with the
// source line and a caret is a pure function of the diagnostic and the text.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace hrcplan {

/// A position in job text; line and column count from 1, column in code points.
/// line == 0 means "no position" (the job was built in C++).
struct SourcePos {
    std::uint32_t line = 0;
    std::uint32_t column = 0;
    std::uint32_t offset = 0; ///< byte offset, for the caret line

    [[nodiscard]] bool known() const noexcept { return line != 0; }
    friend bool operator==(const SourcePos&, const SourcePos&) = default;
};

enum class Severity : std::uint8_t { note, warning, error };

[[nodiscard]] std::string_view to_string(Severity s) noexcept;

struct Diagnostic {
    Severity severity = Severity::error;
    std::string code;    ///< stable, kebab-case: "unknown-task", "cycle", ...
    std::string message; ///< one line, in the job's words
    SourcePos pos;

    friend bool operator==(const Diagnostic&, const Diagnostic&) = default;
};

/// An ordered list of diagnostics. Cheap to append to; O(n) queries.
class Diagnostics {
  public:
    void error(std::string code, std::string message, SourcePos pos = {});
    void warning(std::string code, std::string message, SourcePos pos = {});
    void add(Diagnostic d);
    void append(const Diagnostics& other);

    [[nodiscard]] bool has_errors() const noexcept;
    [[nodiscard]] std::size_t error_count() const noexcept;
    [[nodiscard]] std::size_t warning_count() const noexcept;
    [[nodiscard]] const std::vector<Diagnostic>& items() const noexcept { return items_; }
    [[nodiscard]] bool empty() const noexcept { return items_.empty(); }
    [[nodiscard]] std::size_t size() const noexcept { return items_.size(); }

    /// Turns every warning into an error (`--werror`).
    void promote_warnings();

  private:
    std::vector<Diagnostic> items_;
};

/// Maps byte offsets of a text to lines and code-point columns. O(n) to build,
/// O(log lines) per query.
class LineIndex {
  public:
    explicit LineIndex(std::string_view text);
    [[nodiscard]] SourcePos position(std::size_t offset) const;
    /// The text of line `line` (1-based) without its line break.
    [[nodiscard]] std::string_view line_text(std::uint32_t line) const;

  private:
    std::string_view text_;
    std::vector<std::size_t> starts_;
    // Positions are mostly asked in increasing order on one line: continue the
    // column count from the last answer instead of rescanning a long line.
    mutable SourcePos last_{};
};

/// `file:line:column: severity: message`, then the source line and a caret when
/// the position is known and the source is given. Non-printable bytes in the
/// echoed line are shown as `\xNN`, and very long lines are cut around the caret.
[[nodiscard]] std::string render(const Diagnostic& d, std::string_view file,
                                 std::string_view source = {});

/// All diagnostics, each rendered, in order.
[[nodiscard]] std::string render(const Diagnostics& ds, std::string_view file,
                                 std::string_view source = {});

} // namespace hrcplan
