// The job language in Spirit X3 (docs/language.md#grammar-ebnf). Include only from
// grammar.cpp.
//
// Rules build the JobSpec directly through semantic actions; positions come from
// each action's matched range. Expectation points (`>`) make every error carry the
// position of the token that broke the rule.
#pragma once

#include "grammar.hpp"

#include <boost/fusion/include/at_c.hpp>
#include <boost/spirit/home/x3.hpp>

#include <charconv>

namespace hrcplan::parse {
struct position_parser;
} // namespace hrcplan::parse

// What an expectation failure says it expected: a semantic action or a leading
// position marker must not hide the name of the rule it wraps.
namespace boost::spirit::x3 {
template <class Subject, class Action> struct get_info<action<Subject, Action>> {
    using result_type = std::string;
    std::string operator()(action<Subject, Action> const& p) const { return what(p.subject); }
};
template <class Right> struct get_info<sequence<hrcplan::parse::position_parser, Right>> {
    using result_type = std::string;
    std::string operator()(sequence<hrcplan::parse::position_parser, Right> const& p) const {
        return what(p.right);
    }
};
} // namespace boost::spirit::x3

namespace hrcplan::parse {

namespace x3 = boost::spirit::x3;

struct state_tag;

template <class Ctx> ParseState& state(Ctx const& ctx) {
    return x3::get<state_tag>(ctx).get();
}

/// Where a token starts; turned into a line and column only by the action that
/// keeps it (alternatives that fail never pay for the line lookup).
struct Mark {
    const char* at = nullptr;
};

/// Consumes nothing; its attribute is a Mark at the next token. Put it in front
/// of whatever needs a position: X3's `_where` is not the matched range.
struct position_parser : x3::parser<position_parser> {
    using attribute_type = Mark;
    static bool const has_attribute = true;

    template <class It, class Ctx, class RCtx, class Attr>
    bool parse(It& first, It const& last, Ctx const& ctx, RCtx&, Attr& attr) const {
        x3::skip_over(first, last, ctx);
        x3::traits::move_to(Mark{&*first}, attr);
        return true;
    }
};
position_parser const pos{};

template <class Ctx> SourcePos to_pos(Ctx& ctx, Mark m) {
    return state(ctx).pos(m.at);
}

template <class Ctx> decltype(auto) at(Ctx& ctx, auto index) {
    return boost::fusion::at_c<decltype(index)::value>(x3::_attr(ctx));
}

/// The position in element 0 of the action's attribute.
template <class Ctx> SourcePos pos_at(Ctx& ctx) {
    return to_pos(ctx, boost::fusion::at_c<0>(x3::_attr(ctx)));
}
using _0 = std::integral_constant<int, 0>;
using _1 = std::integral_constant<int, 1>;
using _2 = std::integral_constant<int, 2>;

// ------------------------------------------------------------ lexical parsers

/// `"..."` with `\"` and `\\`; a string ends on its line.
struct string_parser : x3::parser<string_parser> {
    using attribute_type = std::string;
    static bool const has_attribute = true;

    template <class It, class Ctx, class RCtx, class Attr>
    bool parse(It& first, It const& last, Ctx const& ctx, RCtx&, Attr& attr) const {
        x3::skip_over(first, last, ctx);
        if (first == last || *first != '"')
            return false;
        It open = first;
        It i = first;
        ++i;
        std::string out;
        for (;;) {
            if (i == last || *i == '\n' || *i == '\r')
                throw SyntaxError{&*open,
                                  "unterminated string: the closing '\"' is missing on this line"};
            char c = *i;
            if (c == '"') {
                ++i;
                break;
            }
            if (c == '\\') {
                It esc = i;
                ++i;
                if (i == last || (*i != '"' && *i != '\\'))
                    throw SyntaxError{&*esc,
                                      "unknown escape in string: only \\\" and \\\\ are allowed"};
                out += *i;
                ++i;
                continue;
            }
            if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
                throw SyntaxError{&*i, "control character in string"};
            out += c;
            ++i;
        }
        first = i;
        x3::traits::move_to(out, attr);
        return true;
    }
};

inline bool formula_char(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '&' || c == '|' || c == '(' ||
           c == ')';
}

/// Looks ahead over the formula that follows and refuses brackets nested deeper
/// than max_formula_depth before the recursive rules see them. Consumes nothing.
struct depth_guard_parser : x3::parser<depth_guard_parser> {
    using attribute_type = x3::unused_type;
    static bool const has_attribute = false;

    template <class It, class Ctx, class RCtx, class Attr>
    bool parse(It& first, It const& last, Ctx const&, RCtx&, Attr&) const {
        int depth = 0;
        for (It i = first; i != last;) {
            char c = *i;
            if (c == '#') { // comment
                while (i != last && *i != '\n')
                    ++i;
                continue;
            }
            if (static_cast<unsigned char>(c) == 0xE2 && last - i >= 3 &&
                static_cast<unsigned char>(i[1]) == 0x88 &&
                (static_cast<unsigned char>(i[2]) == 0xA7 ||
                 static_cast<unsigned char>(i[2]) == 0xA8)) {
                i += 3; // ∧ ∨
                continue;
            }
            if (!formula_char(c))
                break;
            if (c == '(' && ++depth > 64)
                throw SyntaxError{&*i,
                                  "brackets nested deeper than 64 levels in a precedence formula"};
            if (c == ')')
                --depth;
            ++i;
        }
        return true;
    }
};

string_parser const string_lit{};
depth_guard_parser const depth_guard{};

auto const ident_char = x3::char_("a-zA-Z0-9_");
inline bool ident_byte_x3(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

#define HRCPLAN_KEYWORD(word)                                                                      \
    x3::rule<class kw_##word##_r> const kw_##word = "'" #word "'";                                 \
    auto const kw_##word##_def = x3::lexeme[x3::lit(#word) >> !ident_char];                        \
    BOOST_SPIRIT_DEFINE(kw_##word)

HRCPLAN_KEYWORD(job)
HRCPLAN_KEYWORD(actor)
HRCPLAN_KEYWORD(human)
HRCPLAN_KEYWORD(robot)
HRCPLAN_KEYWORD(levels)
HRCPLAN_KEYWORD(optional)
HRCPLAN_KEYWORD(task)
HRCPLAN_KEYWORD(by)
HRCPLAN_KEYWORD(any)
HRCPLAN_KEYWORD(after)
HRCPLAN_KEYWORD(level)
HRCPLAN_KEYWORD(duration)
HRCPLAN_KEYWORD(uses)
HRCPLAN_KEYWORD(retries)
HRCPLAN_KEYWORD(final)
HRCPLAN_KEYWORD(restore)
HRCPLAN_KEYWORD(correct)
HRCPLAN_KEYWORD(true)

#undef HRCPLAN_KEYWORD

inline bool is_keyword(std::string_view s) {
    static constexpr std::string_view words[] = {
        "job",   "actor", "human",    "robot", "levels",  "optional", "task",    "by",      "any",
        "after", "level", "duration", "uses",  "retries", "final",    "restore", "correct", "true"};
    for (auto w : words)
        if (w == s)
            return true;
    return false;
}

// ------------------------------------------------------------------- rules

x3::rule<class ident_r, std::string> const ident = "identifier";
x3::rule<class level_value_r, unsigned> const level_value = "integer";
x3::rule<class levels_value_r, unsigned> const levels_value = "integer";
x3::rule<class retries_value_r, unsigned> const retries_value = "integer";
x3::rule<class number_r, double> const number = "number";
x3::rule<class description_r, std::string> const description = "description string";
x3::rule<class factor_r, FormulaSpec> const factor = "task id, 'true' or '('";
x3::rule<class term_r, FormulaSpec> const term = "formula";
x3::rule<class expr_r, FormulaSpec> const expr = "formula";
x3::rule<class who_r, WhoSpec> const who = "actor name, 'any human' or 'any robot'";
x3::rule<class kind_r, ActorKind> const kind = "'human' or 'robot'";
x3::rule<class actor_r, ActorSpec> const actor = "actor declaration";
x3::rule<class task_r, TaskSpec> const task = "task";
x3::rule<class block_r, std::vector<TaskSpec>, true> const block = "'{'";
x3::rule<class header_r, std::string> const header = "job header";
x3::rule<class close_recovery_r> const close_recovery = "'}' to end the recovery section";
x3::rule<class close_block_r> const close_block = "'}' to end the block";
auto const close_recovery_def = x3::lit('}');
auto const close_block_def = x3::lit('}');

auto const ident_def = x3::raw[x3::lexeme[x3::char_("a-zA-Z_") >> *ident_char]][([](auto& ctx) {
    auto& r = x3::_attr(ctx);
    std::string s(r.begin(), r.end());
    x3::_pass(ctx) = !is_keyword(s);
    x3::_val(ctx) = std::move(s);
})];

/// The end of what a user meant as one number: `3.5`, `1e308`, `2x`.
inline const char* number_token_end(const char* i, const char* last) {
    while (i != last && (ident_byte_x3(*i) || *i == '.' ||
                         ((*i == '+' || *i == '-') && (i[-1] == 'e' || i[-1] == 'E'))))
        ++i;
    return i;
}

/// All the digits, then a range check: `99999999999` is one clear error, not a
/// number followed by stray digits; `3.5` or `1e308` where a whole number belongs
/// is "`what` must be a whole number", not a confusing error at the next token.
/// (`1..2` is two numbers: a dot must be followed by a digit to belong.)
struct whole_parser : x3::parser<whole_parser> {
    using attribute_type = unsigned;
    static bool const has_attribute = true;
    const char* what;
    const char* range = "";

    template <class It, class Ctx, class RCtx, class Attr>
    bool parse(It& first, It const& last, Ctx const& ctx, RCtx&, Attr& attr) const {
        x3::skip_over(first, last, ctx);
        It i = first;
        while (i != last && *i >= '0' && *i <= '9')
            ++i;
        if (i == first)
            return false;
        bool fraction = i != last && *i == '.' && i + 1 != last && i[1] >= '0' && i[1] <= '9';
        if (fraction || (i != last && ident_byte_x3(*i)))
            throw SyntaxError{first, std::string(what) + " must be a whole number" + range +
                                         ", found '" +
                                         std::string(first, number_token_end(i, last)) + "'"};
        unsigned value = 0;
        auto res = std::from_chars(&*first, &*first + (i - first), value);
        if (res.ec != std::errc{} || value > 999999)
            throw SyntaxError{&*first, "number too large (at most 999999)"};
        first = i;
        x3::traits::move_to(value, attr);
        return true;
    }
};

auto const level_value_def = whole_parser{{}, "a level", " from 1 to 100"};
auto const levels_value_def = whole_parser{{}, "levels", " from 1 to 100"};
auto const retries_value_def = whole_parser{{}, "retries"};

// A duration: digits with at most three decimals, because the checks (Z3, the
// simulator, replay) count time in thousandths: `0.0004` would be 0 there.
auto const number_def =
    x3::raw[x3::lexeme[+x3::char_("0-9") >> -(x3::char_('.') >> +x3::char_("0-9"))]]
           [([](auto& ctx) {
               auto& r = x3::_attr(ctx);
               std::string s(r.begin(), r.end());
               const char* end = &*r.begin() + s.size();
               const char* last = state(ctx).end;
               if (end != last && (ident_byte_x3(*end) || *end == '.'))
                   throw SyntaxError{&*r.begin(),
                                     "a duration is a decimal number such as 2 or 0.5, found '" +
                                         std::string(&*r.begin(), number_token_end(end, last)) +
                                         "'"};
               if (auto dot = s.find('.'); dot != std::string::npos) {
                   auto significant = s.find_last_not_of('0');
                   if (significant > dot + 3)
                       throw SyntaxError{
                           &*r.begin(),
                           "duration " + s +
                               " is not a whole number of thousandths: durations have at most "
                               "3 decimals"};
               }
               double d = 0;
               auto res = std::from_chars(s.data(), s.data() + s.size(), d);
               x3::_pass(ctx) = res.ec == std::errc{};
               x3::_val(ctx) = d;
           })];

auto const description_def = string_lit;

auto const and_op = x3::lit('&') | x3::lit("\xE2\x88\xA7");
auto const or_op = x3::lit('|') | x3::lit("\xE2\x88\xA8");

auto const set_val = [](auto& ctx) { x3::_val(ctx) = std::move(x3::_attr(ctx)); };

template <FormulaSpec::Kind K> struct append_operand {
    template <class Ctx> void operator()(Ctx& ctx) const {
        FormulaSpec& v = x3::_val(ctx);
        if (v.kind != K) {
            FormulaSpec wrapped;
            wrapped.kind = K;
            wrapped.pos = v.pos;
            wrapped.operands.push_back(std::move(v));
            v = std::move(wrapped);
        }
        FormulaSpec op = std::move(x3::_attr(ctx));
        if (op.kind == K)
            for (auto& inner : op.operands)
                v.operands.push_back(std::move(inner));
        else
            v.operands.push_back(std::move(op));
    }
};

auto const factor_def = (pos >> ident)[([](auto& ctx) {
                            x3::_val(ctx) = FormulaSpec::ref(std::move(at(ctx, _1{})), pos_at(ctx));
                        })] |
                        (pos >> kw_true)[([](auto& ctx) {
                            x3::_val(ctx) = FormulaSpec::truth(to_pos(ctx, x3::_attr(ctx)));
                        })] |
                        (x3::lit('(') > expr > x3::lit(')'))[set_val];

auto const term_def = factor[set_val] >>
                      *(and_op > factor[append_operand<FormulaSpec::Kind::all>{}]);
auto const expr_def = term[set_val] >> *(or_op > term[append_operand<FormulaSpec::Kind::any>{}]);

auto const kind_def = kw_human[([](auto& ctx) { x3::_val(ctx) = ActorKind::human; })] |
                      kw_robot[([](auto& ctx) { x3::_val(ctx) = ActorKind::robot; })];

auto const who_def = ((pos >> kw_any) > kind)[([](auto& ctx) {
                         WhoSpec w;
                         w.any = true;
                         w.kind = at(ctx, _1{});
                         w.pos = pos_at(ctx);
                         x3::_val(ctx) = w;
                     })] |
                     (pos >> ident)[([](auto& ctx) {
                         WhoSpec w;
                         w.actor = at(ctx, _1{});
                         w.pos = pos_at(ctx);
                         x3::_val(ctx) = w;
                     })];

template <class Ctx> void duplicate(Ctx& ctx, std::string_view what, SourcePos p) {
    if (state(ctx).may_report())
        state(ctx).diagnostics->error("duplicate-attribute",
                                      "'" + std::string(what) + "' is given twice", p);
}

auto const actor_def =
    kw_actor > (pos >> ident)[([](auto& ctx) {
        x3::_val(ctx).name = at(ctx, _1{});
        x3::_val(ctx).pos = pos_at(ctx);
    })] > kind[([](auto& ctx) { x3::_val(ctx).kind = x3::_attr(ctx); })] >
    *(((pos >> kw_levels) > levels_value > x3::lit("..") > levels_value)[([](auto& ctx) {
          auto& a = x3::_val(ctx);
          if (a.levels)
              return duplicate(ctx, "levels", pos_at(ctx));
          a.levels = std::pair{static_cast<int>(at(ctx, _1{})), static_cast<int>(at(ctx, _2{}))};
          a.levels_pos = pos_at(ctx);
      })] |
      (pos >> kw_optional)[([](auto& ctx) {
          auto& a = x3::_val(ctx);
          if (a.optional)
              duplicate(ctx, "optional", to_pos(ctx, x3::_attr(ctx)));
          a.optional = true;
      })]);

auto const task_attribute = ((pos >> kw_after) > depth_guard > expr)[([](auto& ctx) {
                                auto& t = x3::_val(ctx);
                                if (t.after)
                                    return duplicate(ctx, "after", pos_at(ctx));
                                t.after = std::move(at(ctx, _1{}));
                            })] |
                            ((pos >> kw_level) > level_value)[([](auto& ctx) {
                                auto& t = x3::_val(ctx);
                                if (t.level)
                                    return duplicate(ctx, "level", pos_at(ctx));
                                t.level = static_cast<int>(at(ctx, _1{}));
                                t.level_pos = pos_at(ctx);
                            })] |
                            ((pos >> kw_duration) > number)[([](auto& ctx) {
                                auto& t = x3::_val(ctx);
                                if (t.duration)
                                    return duplicate(ctx, "duration", pos_at(ctx));
                                t.duration = at(ctx, _1{});
                                t.duration_pos = pos_at(ctx);
                            })] |
                            ((pos >> kw_uses) > (ident % ','))[([](auto& ctx) {
                                auto& t = x3::_val(ctx);
                                if (t.uses_pos.known())
                                    return duplicate(ctx, "uses", pos_at(ctx));
                                t.uses = std::move(at(ctx, _1{}));
                                t.uses_pos = pos_at(ctx);
                            })] |
                            ((pos >> kw_retries) > retries_value)[([](auto& ctx) {
                                auto& t = x3::_val(ctx);
                                if (t.retries)
                                    return duplicate(ctx, "retries", pos_at(ctx));
                                t.retries = static_cast<int>(at(ctx, _1{}));
                                t.retries_pos = pos_at(ctx);
                            })] |
                            (pos >> kw_final)[([](auto& ctx) {
                                auto& t = x3::_val(ctx);
                                if (t.final_pos.known())
                                    return duplicate(ctx, "final", to_pos(ctx, x3::_attr(ctx)));
                                t.final = true;
                                t.final_pos = to_pos(ctx, x3::_attr(ctx));
                            })];

auto const recovery =
    x3::lit('{')[([](auto& ctx) { x3::_val(ctx).has_recovery = true; })] >
    -(kw_restore > block)[([](auto& ctx) { x3::_val(ctx).restore = std::move(x3::_attr(ctx)); })] >
    -(kw_correct > block)[([](auto& ctx) { x3::_val(ctx).correct = std::move(x3::_attr(ctx)); })] >
    close_recovery;

auto const task_def = kw_task > (pos >> ident)[([](auto& ctx) {
                          x3::_val(ctx).id = at(ctx, _1{});
                          x3::_val(ctx).pos = pos_at(ctx);
                      })] > description[([](auto& ctx) {
                          x3::_val(ctx).description = std::move(x3::_attr(ctx));
                      })] > kw_by
                      > who[([](auto& ctx) { x3::_val(ctx).who = std::move(x3::_attr(ctx)); })] >
                      *task_attribute > -recovery;

auto const enter_block = [](auto& ctx) {
    if (++state(ctx).block_depth > max_block_depth) {
        throw SyntaxError{x3::_attr(ctx).at, "recovery blocks nested deeper than 8 levels"};
    }
};
auto const leave_block = [](auto& ctx) { --state(ctx).block_depth; };

auto const block_def =
    x3::omit[(pos >> x3::lit('{'))[enter_block]] > *task > close_block[leave_block];

auto const header_def = kw_job > description;

BOOST_SPIRIT_DEFINE(ident, level_value, levels_value, retries_value, number, description, factor,
                    term, expr, kind, who, actor, task, block, header, close_recovery, close_block)

} // namespace hrcplan::parse
