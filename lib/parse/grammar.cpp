// The one translation unit that instantiates the grammar, and the driver around
// it: encoding checks, declaration-by-declaration parsing, error recovery at the
// next top-level `task` or `actor`, and conversion of X3's errors to diagnostics.
#include "grammar_def.hpp"

#include <hrcplan/parse.hpp>

namespace hrcplan::parse {

const char* skip_blank(const char* it, const char* end) noexcept {
    while (it != end) {
        if (*it == ' ' || *it == '\t' || *it == '\r' || *it == '\n') {
            ++it;
        } else if (*it == '#') {
            while (it != end && *it != '\n')
                ++it;
        } else {
            break;
        }
    }
    return it;
}

SourcePos ParseState::pos(const char* it) const {
    return at(skip_blank(it, end));
}

SourcePos ParseState::at(const char* it) const {
    SourcePos p = lines->position(static_cast<std::size_t>(it - begin));
    if (bom && p.line == 1 && p.column > 1)
        --p.column;
    return p;
}

bool ParseState::may_report() {
    if (capped)
        return false;
    if (++reported > max_parse_diagnostics) {
        capped = true;
        diagnostics->add(
            {Severity::note,
             "too-many-errors",
             "too many errors; stopping after " + std::to_string(max_parse_diagnostics),
             {}});
        return false;
    }
    return true;
}

namespace {

auto const skipper = x3::char_(" \t\r\n") | x3::lexeme['#' >> *(x3::char_ - x3::char_('\n'))];

bool ident_byte(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

// What stands at `it`, for "expected X, found Y".
std::string describe_token(const char* it, const char* end) {
    it = skip_blank(it, end);
    if (it == end)
        return "end of file";
    if (*it == '"')
        return "a string";
    if (ident_byte(*it)) {
        const char* e = it;
        while (e != end && ident_byte(*e) && e - it < 40)
            ++e;
        return "'" + std::string(it, e) + "'";
    }
    auto c = static_cast<unsigned char>(*it);
    if (c >= 0x80) {
        std::size_t n = c >= 0xF0 ? 4 : c >= 0xE0 ? 3 : 2;
        return "'" + std::string(it, std::min<std::size_t>(n, static_cast<std::size_t>(end - it))) +
               "' (names are ASCII: letters, digits and _; other text goes in \"...\")";
    }
    return "'" + std::string(1, *it) + "'";
}

// First offending byte of invalid UTF-8, or nullptr.
const char* invalid_utf8(const char* it, const char* end) {
    while (it != end) {
        auto c = static_cast<unsigned char>(*it);
        if (c < 0x80) {
            ++it;
            continue;
        }
        std::size_t n = 0;
        std::uint32_t cp = 0;
        if ((c & 0xE0u) == 0xC0u) {
            n = 1;
            cp = c & 0x1Fu;
        } else if ((c & 0xF0u) == 0xE0u) {
            n = 2;
            cp = c & 0x0Fu;
        } else if ((c & 0xF8u) == 0xF0u) {
            n = 3;
            cp = c & 0x07u;
        } else {
            return it;
        }
        if (static_cast<std::size_t>(end - it) <= n)
            return it;
        for (std::size_t k = 1; k <= n; ++k) {
            auto cc = static_cast<unsigned char>(it[k]);
            if ((cc & 0xC0u) != 0x80u)
                return it;
            cp = (cp << 6) | (cc & 0x3Fu);
        }
        bool overlong = (n == 1 && cp < 0x80) || (n == 2 && cp < 0x800) || (n == 3 && cp < 0x10000);
        if (overlong || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
            return it;
        it += n + 1;
    }
    return nullptr;
}

// Recovery: from the start of the declaration that failed, the next `task` or
// `actor` keyword outside any block, at or after `error`. Strings end at the end
// of their line; comments are skipped.
const char* resume_point(const char* decl, const char* error, const char* end) {
    int depth = 0;
    const char* it = decl;
    bool first = true;
    while (it != end) {
        char c = *it;
        if (c == '#') {
            while (it != end && *it != '\n')
                ++it;
            continue;
        }
        if (c == '"') {
            ++it;
            while (it != end && *it != '"' && *it != '\n') {
                if (*it == '\\' && it + 1 != end && it[1] != '\n')
                    ++it;
                ++it;
            }
            if (it != end && *it == '"')
                ++it;
            continue;
        }
        if (c == '{') {
            ++depth;
        } else if (c == '}') {
            depth = depth > 0 ? depth - 1 : 0;
        } else if (ident_byte(c)) {
            const char* e = it;
            while (e != end && ident_byte(*e))
                ++e;
            std::string_view word(it, static_cast<std::size_t>(e - it));
            if (!first && depth == 0 && it >= error && (word == "task" || word == "actor"))
                return it;
            first = false;
            it = e;
            continue;
        }
        first = false;
        ++it;
    }
    return end;
}

// An upper bound for reserving: lines whose first word is `word`.
std::size_t count_lines_starting_with(const char* it, const char* end, std::string_view word) {
    std::size_t n = 0;
    std::string_view text(it, static_cast<std::size_t>(end - it));
    for (std::size_t at = 0; at < text.size();) {
        std::size_t first = text.find_first_not_of(" \t", at);
        if (first == std::string_view::npos)
            break;
        if (text.compare(first, word.size(), word) == 0)
            ++n;
        std::size_t next = text.find('\n', first);
        if (next == std::string_view::npos)
            break;
        at = next + 1;
    }
    return n;
}

struct CommentGap {
    std::string trailing;           ///< on the line where the gap starts
    std::vector<std::string> lines; ///< on lines of their own
};

// The comments between two declarations: one on the first line belongs to the
// declaration before, the others to the one after.
CommentGap comments_between(const char* from, const char* to, bool first_line_trails) {
    CommentGap gap;
    bool first_line = first_line_trails;
    for (const char* it = from; it < to;) {
        if (*it == '\n') {
            first_line = false;
            ++it;
        } else if (*it == '#') {
            const char* e = it;
            while (e < to && *e != '\n')
                ++e;
            std::string text(it, e);
            while (!text.empty() &&
                   (text.back() == '\r' || text.back() == ' ' || text.back() == '\t'))
                text.pop_back();
            (first_line ? gap.trailing : gap.lines.emplace_back()) = std::move(text);
            it = e;
        } else {
            ++it;
        }
    }
    return gap;
}

template <class Parser, class Attr>
bool parse_with_state(const char*& it, const char* end, const Parser& p, ParseState& st,
                      Attr& attr) {
    auto const parser = x3::with<state_tag>(std::ref(st))[p];
    return x3::phrase_parse(it, end, parser, skipper, attr, x3::skip_flag::dont_post_skip);
}

class Driver {
  public:
    Driver(std::string_view text, Diagnostics& diag)
        : text_(text), lines_(text),
          diag_(diag), state_{text.data(), text.data() + text.size(), &lines_, &diag, 0} {}

    std::optional<JobSpec> run() {
        const char* begin = text_.data();
        const char* end = begin + text_.size();
        if (auto nul = std::find(begin, end, '\0'); nul != end) {
            error(nul, "the file contains a NUL byte: this is not a job file");
            return std::nullopt;
        }
        if (const char* bad = invalid_utf8(begin, end)) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "0x%02X",
                          static_cast<unsigned>(static_cast<unsigned char>(*bad)));
            error(bad, std::string("invalid UTF-8 (byte ") + buf + "): job files are UTF-8 text");
            return std::nullopt;
        }
        std::size_t errors_before = diag_.error_count();
        JobSpec spec;
        // a UTF-8 byte order mark (as some editors write) is skipped silently
        if (text_.starts_with("\xEF\xBB\xBF")) {
            state_.bom = true;
            begin += 3;
        }
        const char* it = skip_blank(begin, end);
        if (it == end) {
            error(it, "empty file: a job file starts with job \"name\"");
            return std::nullopt;
        }
        spec.pos = state_.pos(it);
        spec.tasks.reserve(count_lines_starting_with(begin, end, "task "));
        spec.comments = comments_between(begin, it, false).lines;
        // The declaration whose trailing comment the next gap may hold.
        std::string* last_trailing = nullptr;
        const char* last_end = it;
        bool last_was_task = false;
        const char* probe = it;
        if (x3::phrase_parse(probe, end, kw_job, skipper)) {
            attempt(it, end, [&](const char*& i) {
                std::string name;
                if (parse_with_state(i, end, header, state_, name)) {
                    spec.name = std::move(name);
                    last_trailing = &spec.trailing_comment;
                    last_end = i;
                }
            });
        } else {
            error(it, "a job file starts with job \"name\", found " + describe_token(it, end));
        }
        while (!stopped_) {
            it = skip_blank(it, end);
            if (it == end)
                break;
            const char* before = it;
            CommentGap gap = comments_between(last_end, it, last_trailing != nullptr);
            if (last_trailing)
                *last_trailing = std::move(gap.trailing);
            last_trailing = nullptr;
            attempt(it, end, [&](const char*& i) {
                state_.block_depth = 0;
                const char* start = i;
                if (x3::phrase_parse(start, end, kw_task, skipper)) {
                    TaskSpec t;
                    if (parse_with_state(i, end, task, state_, t)) {
                        t.comments = std::move(gap.lines);
                        spec.tasks.push_back(std::move(t));
                        last_trailing = &spec.tasks.back().trailing_comment;
                        last_end = i;
                        last_was_task = true;
                    }
                    return;
                }
                if (x3::phrase_parse(start, end, kw_actor, skipper)) {
                    ActorSpec a;
                    if (parse_with_state(i, end, actor, state_, a)) {
                        a.comments = std::move(gap.lines);
                        spec.actors.push_back(std::move(a));
                        last_trailing = &spec.actors.back().trailing_comment;
                        last_end = i;
                        last_was_task = false;
                    }
                    return;
                }
                if (last_was_task && ident_byte(*i) &&
                    std::find(last_end, static_cast<const char*>(i), '\n') == i)
                    throw SyntaxError{
                        i, "unknown task attribute " + describe_token(i, end) +
                               " (expected after, level, duration, uses, retries, final or '{')"};
                throw SyntaxError{i, "expected 'task' or 'actor', found " + describe_token(i, end)};
            });
            if (it == before) { // a parse that neither advanced nor threw: never loop
                error(it, "expected 'task' or 'actor', found " + describe_token(it, end));
                it = resume_point(it, it + 1, end);
            }
        }
        if (diag_.error_count() != errors_before)
            return std::nullopt;
        CommentGap gap = comments_between(last_end, end, last_trailing != nullptr);
        if (last_trailing)
            *last_trailing = std::move(gap.trailing);
        spec.end_comments = std::move(gap.lines);
        return spec;
    }

    std::optional<FormulaSpec> formula() {
        const char* begin = text_.data();
        const char* end = begin + text_.size();
        if (std::find(begin, end, '\0') != end || invalid_utf8(begin, end)) {
            error(begin, "invalid bytes in formula");
            return std::nullopt;
        }
        FormulaSpec f;
        const char* it = begin;
        attempt(it, end, [&](const char*& i) {
            if (!parse_with_state(i, end, depth_guard > expr > x3::eoi, state_, f))
                throw SyntaxError{i, "expected a formula, found " + describe_token(i, end)};
        });
        if (diag_.has_errors())
            return std::nullopt;
        return f;
    }

  private:
    // Runs one declaration's parse; on an error reports it and moves `it` to where
    // parsing can resume.
    template <class F> void attempt(const char*& it, const char* end, F&& body) {
        const char* start = it;
        const char* where = nullptr;
        std::string message;
        try {
            body(it);
            return;
        } catch (const x3::expectation_failure<const char*>& e) {
            where = skip_blank(e.where(), end);
            message = "expected " + e.which() + ", found " + describe_token(where, end);
        } catch (const SyntaxError& e) {
            where = e.where;
            message = e.message;
        }
        error(where, message);
        it = resume_point(start, where, end);
    }

    void error(const char* where, std::string message) {
        if (state_.capped) {
            stopped_ = true;
            return;
        }
        if (++syntax_errors_ > max_syntax_errors) {
            if (!stopped_)
                diag_.add(
                    {Severity::note,
                     "too-many-errors",
                     "too many syntax errors; stopping after " + std::to_string(max_syntax_errors),
                     {}});
            stopped_ = true;
            return;
        }
        if (!state_.may_report()) {
            stopped_ = true;
            return;
        }
        diag_.error("syntax", std::move(message), state_.at(where));
    }

    std::string_view text_;
    LineIndex lines_;
    Diagnostics& diag_;
    ParseState state_;
    std::size_t syntax_errors_ = 0;
    bool stopped_ = false;
};

} // namespace
} // namespace hrcplan::parse

namespace hrcplan {

std::optional<JobSpec> parse_job_spec(std::string_view text, Diagnostics& diagnostics) {
    return parse::Driver(text, diagnostics).run();
}

std::optional<FormulaSpec> parse_formula(std::string_view text, Diagnostics& diagnostics) {
    return parse::Driver(text, diagnostics).formula();
}

ParseResult parse_job(std::string_view text) {
    ParseResult result;
    if (auto spec = parse_job_spec(text, result.diagnostics)) {
        auto job = build_job(*spec, result.diagnostics);
        if (!result.diagnostics.has_errors())
            result.job = std::move(job);
    }
    return result;
}

} // namespace hrcplan
