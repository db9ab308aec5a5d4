#include <hrcplan/detail/job_data.hpp>
#include <hrcplan/print.hpp>

#include <algorithm>
#include <charconv>

namespace hrcplan {

std::string quote(std::string_view text) {
    std::string out = "\"";
    for (char c : text) {
        if (c == '"' || c == '\\')
            out += '\\';
        out += c;
    }
    out += '"';
    return out;
}

namespace {

std::string number(double d) {
    char buf[64];
    auto [end, ec] = std::to_chars(buf, buf + sizeof buf, d, std::chars_format::fixed);
    return std::string(buf, end);
}

void formula(const Job& job, FormulaView f, bool in_operator, std::string& out) {
    using K = FormulaView::Kind;
    switch (f.kind()) {
    case K::truth:
        out += "true";
        return;
    case K::ref:
        out += job.id(f.task());
        return;
    case K::all:
    case K::any: {
        // `&` inside `|` is bracketed for reading; `|` inside `&` must be.
        bool brackets = in_operator;
        if (brackets)
            out += '(';
        bool first = true;
        for (FormulaView op : f) {
            if (!first)
                out += f.kind() == K::all ? " & " : " | ";
            first = false;
            formula(job, op, true, out);
        }
        if (brackets)
            out += ')';
        return;
    }
    }
}

void formula(const FormulaSpec& f, bool in_operator, std::string& out) {
    using K = FormulaSpec::Kind;
    switch (f.kind) {
    case K::truth:
        out += "true";
        return;
    case K::ref:
        out += f.id;
        return;
    case K::all:
    case K::any: {
        if (in_operator)
            out += '(';
        for (std::size_t i = 0; i < f.operands.size(); ++i) {
            if (i)
                out += f.kind == K::all ? " & " : " | ";
            formula(f.operands[i], true, out);
        }
        if (in_operator)
            out += ')';
        return;
    }
    }
}

void task(const Job& job, TaskId t, const std::string& indent, std::string& out);

void block(const Job& job, BlockId b, const std::string& indent, std::string& out) {
    const Block& blk = job.block(b);
    out += indent + std::string(to_string(blk.kind)) + " {\n";
    for (TaskId t = blk.first; t < blk.first + blk.count; ++t)
        task(job, t, indent + "  ", out);
    out += indent + "}\n";
}

void task(const Job& job, TaskId t, const std::string& indent, std::string& out) {
    out += indent + "task " + std::string(job.id(t)) + " " + quote(job.description(t)) + " by " +
           job.who_text(t);
    FormulaView f = job.precedence(t);
    if (f.kind() != FormulaView::Kind::truth)
        out += " after " + print_formula(job, f);
    if (job.level(t) != 1)
        out += " level " + std::to_string(job.level(t));
    if (job.duration(t) != 1.0)
        out += " duration " + number(job.duration(t));
    auto res = job.resources(t);
    if (!res.empty()) {
        out += " uses ";
        for (std::size_t i = 0; i < res.size(); ++i) {
            if (i)
                out += ", ";
            out += job.resource_name(res[i]);
        }
    }
    if (job.retries(t) != 0)
        out += " retries " + std::to_string(job.retries(t));
    if (job.is_top_level(t) && job.final_task() == t)
        out += " final";
    BlockId restore = job.restore_block(t), correct = job.correct_block(t);
    if (restore == no_block && correct == no_block) {
        out += '\n';
        return;
    }
    out += " {\n";
    if (restore != no_block)
        block(job, restore, indent + "  ", out);
    if (correct != no_block)
        block(job, correct, indent + "  ", out);
    out += indent + "}\n";
}

} // namespace

std::string print_formula(const Job& job, FormulaView f) {
    std::string out;
    formula(job, f, false, out);
    return out;
}

std::string print_formula(const FormulaSpec& f) {
    std::string out;
    formula(f, false, out);
    return out;
}

namespace {

const detail::Comments* comments_of(const std::vector<detail::Comments>& sparse,
                                    std::uint32_t index) {
    auto it =
        std::lower_bound(sparse.begin(), sparse.end(), index,
                         [](const detail::Comments& c, std::uint32_t i) { return c.index < i; });
    return it != sparse.end() && it->index == index ? &*it : nullptr;
}

void lines(const std::vector<std::string>& comments, std::string& out) {
    for (const auto& c : comments)
        out += c + "\n";
}

// Appends `text` (ending in a newline) with the trailing comment on its last line.
void with_trailing(std::string text, const std::string& trailing, std::string& out) {
    if (!trailing.empty()) {
        text.pop_back();
        text += "  " + trailing + "\n";
    }
    out += text;
}

} // namespace

std::string print(const Job& job) {
    const auto& d = detail::data_of(job);
    std::string out;
    lines(d.header_comments.leading, out);
    with_trailing("job " + quote(job.name()) + "\n", d.header_comments.trailing, out);
    if (job.actor_count())
        out += '\n';
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        const Actor& actor = job.actor(a);
        const auto* c = comments_of(d.actor_comments, a);
        if (c)
            lines(c->leading, out);
        std::string line = "actor " + actor.name + " " + std::string(to_string(actor.kind));
        if (actor.kind == ActorKind::human && (actor.min_level != 1 || actor.max_level != 1))
            line += " levels " + std::to_string(actor.min_level) + ".." +
                    std::to_string(actor.max_level);
        if (actor.optional)
            line += " optional";
        with_trailing(line + "\n", c ? c->trailing : std::string(), out);
    }
    for (TaskId t = 0; t < job.top_level_count(); ++t) {
        const auto* c = comments_of(d.task_comments, t);
        if (t == 0 || (c && !c->leading.empty()))
            out += '\n'; // a commented task opens a section
        if (c)
            lines(c->leading, out);
        std::string text;
        task(job, t, "", text);
        with_trailing(std::move(text), c ? c->trailing : std::string(), out);
    }
    if (!d.end_comments.empty()) {
        out += '\n';
        lines(d.end_comments, out);
    }
    return out;
}

} // namespace hrcplan
