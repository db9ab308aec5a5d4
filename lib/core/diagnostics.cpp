#include <hrcplan/diagnostics.hpp>

#include <algorithm>
#include <cstdio>

namespace hrcplan {

std::string_view to_string(Severity s) noexcept {
    switch (s) {
    case Severity::note:
        return "note";
    case Severity::warning:
        return "warning";
    case Severity::error:
        return "error";
    }
    return "error";
}

void Diagnostics::error(std::string code, std::string message, SourcePos pos) {
    items_.push_back({Severity::error, std::move(code), std::move(message), pos});
}

void Diagnostics::warning(std::string code, std::string message, SourcePos pos) {
    items_.push_back({Severity::warning, std::move(code), std::move(message), pos});
}

void Diagnostics::add(Diagnostic d) {
    items_.push_back(std::move(d));
}

void Diagnostics::append(const Diagnostics& other) {
    items_.insert(items_.end(), other.items_.begin(), other.items_.end());
}

bool Diagnostics::has_errors() const noexcept {
    return error_count() != 0;
}

std::size_t Diagnostics::error_count() const noexcept {
    return static_cast<std::size_t>(
        std::count_if(items_.begin(), items_.end(),
                      [](const Diagnostic& d) { return d.severity == Severity::error; }));
}

std::size_t Diagnostics::warning_count() const noexcept {
    return static_cast<std::size_t>(
        std::count_if(items_.begin(), items_.end(),
                      [](const Diagnostic& d) { return d.severity == Severity::warning; }));
}

void Diagnostics::promote_warnings() {
    for (auto& d : items_)
        if (d.severity == Severity::warning)
            d.severity = Severity::error;
}

LineIndex::LineIndex(std::string_view text) : text_(text) {
    starts_.push_back(0);
    for (std::size_t i = 0; i < text.size(); ++i)
        if (text[i] == '\n')
            starts_.push_back(i + 1);
}

SourcePos LineIndex::position(std::size_t offset) const {
    offset = std::min(offset, text_.size());
    auto it = std::upper_bound(starts_.begin(), starts_.end(), offset);
    auto line = static_cast<std::uint32_t>(it - starts_.begin());
    std::size_t start = starts_[line - 1];
    std::uint32_t column = 1;
    if (last_.line == line && last_.offset <= offset) {
        start = last_.offset;
        column = last_.column;
    }
    for (std::size_t i = start; i < offset; ++i)
        if ((static_cast<unsigned char>(text_[i]) & 0xC0u) != 0x80u) // not a continuation byte
            ++column;
    last_ = SourcePos{line, column, static_cast<std::uint32_t>(offset)};
    return last_;
}

std::string_view LineIndex::line_text(std::uint32_t line) const {
    if (line == 0 || line > starts_.size())
        return {};
    std::size_t start = starts_[line - 1];
    std::size_t end = line < starts_.size() ? starts_[line] - 1 : text_.size();
    std::string_view s = text_.substr(start, end - start);
    if (!s.empty() && s.back() == '\r')
        s.remove_suffix(1);
    return s;
}

namespace {

// Echoes a source line for the caret display: printable ASCII and valid UTF-8 as
// they are, tabs as one space (so the caret lines up), other bytes as \xNN.
// Returns the echoed text and the caret column within it.
std::pair<std::string, std::size_t> echo_line(std::string_view line, std::size_t caret_byte) {
    constexpr std::size_t window = 100;
    std::size_t from = 0;
    if (caret_byte > window / 2 && line.size() > window)
        from = caret_byte - window / 2;
    while (from > 0 && from < line.size() &&
           (static_cast<unsigned char>(line[from]) & 0xC0u) == 0x80u)
        --from;
    std::size_t to = std::min(line.size(), from + window);
    std::string out;
    std::size_t caret = 0;
    if (from > 0) {
        out += "...";
    }
    for (std::size_t i = from; i < to; ++i) {
        if (i == caret_byte)
            caret = out.size();
        auto c = static_cast<unsigned char>(line[i]);
        if (c >= 0x80) { // copy a well-formed UTF-8 sequence whole, escape anything else
            std::size_t n = (c & 0xE0u) == 0xC0u   ? 2
                            : (c & 0xF0u) == 0xE0u ? 3
                            : (c & 0xF8u) == 0xF0u ? 4
                                                   : 0;
            bool valid = n != 0 && i + n <= line.size();
            for (std::size_t k = 1; valid && k < n; ++k)
                valid = (static_cast<unsigned char>(line[i + k]) & 0xC0u) == 0x80u;
            if (valid) {
                out.append(line.substr(i, n));
                i += n - 1;
            } else {
                char buf[8];
                std::snprintf(buf, sizeof buf, "\\x%02X", c);
                out += buf;
            }
        } else if (c == '\t') {
            out += ' ';
        } else if (c < 0x20 || c == 0x7F) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02X", c);
            out += buf;
        } else {
            out += static_cast<char>(c);
        }
    }
    if (caret_byte >= to)
        caret = out.size();
    if (to < line.size())
        out += "...";
    // caret counts code points, not bytes
    std::size_t columns = 0;
    for (std::size_t i = 0; i < caret && i < out.size(); ++i)
        if ((static_cast<unsigned char>(out[i]) & 0xC0u) != 0x80u)
            ++columns;
    return {out, columns};
}

// A message or file name for a terminal: control bytes (a stray ESC in a job file
// that a message quotes) as \xNN, so that no diagnostic can drive the terminal.
std::string printable(std::string_view text) {
    std::string out;
    out.reserve(text.size());
    for (char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        if (c < 0x20 || c == 0x7F) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02X", c);
            out += buf;
        } else {
            out += ch;
        }
    }
    return out;
}

} // namespace

std::string render(const Diagnostic& d, std::string_view file, std::string_view source) {
    std::string out = printable(file);
    if (d.pos.known())
        out += ":" + std::to_string(d.pos.line) + ":" + std::to_string(d.pos.column);
    out += ": ";
    out += to_string(d.severity);
    out += ": ";
    out += printable(d.message);
    out += '\n';
    if (d.pos.known() && !source.empty() && d.pos.offset <= source.size()) {
        std::size_t start = d.pos.offset;
        while (start > 0 && source[start - 1] != '\n')
            --start;
        std::size_t end = source.find('\n', d.pos.offset);
        if (end == std::string_view::npos)
            end = source.size();
        std::string_view line = source.substr(start, end - start);
        if (!line.empty() && line.back() == '\r')
            line.remove_suffix(1); // CRLF: the CR is the line break's, not the line's
        auto [text, caret] = echo_line(line, std::min(d.pos.offset - start, line.size()));
        out += "  " + text + "\n";
        out += "  " + std::string(caret, ' ') + "^\n";
    }
    return out;
}

std::string render(const Diagnostics& ds, std::string_view file, std::string_view source) {
    std::string out;
    for (const auto& d : ds.items())
        out += render(d, file, source);
    return out;
}

} // namespace hrcplan
