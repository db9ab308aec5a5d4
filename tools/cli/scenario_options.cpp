#include "cli/scenario_options.hpp"

#include "cli/commands.hpp"
#include "cli/report.hpp"

#include <ostream>

#include <charconv>
#include <cmath>

namespace hrcplan::cli {

void ScenarioOptions::add_to(CLI::App& app) {
    app.add_option("--level", levels,
                   "operator level: N for every human, or HUMAN=N (repeatable; default: every "
                   "human at the top of its levels)");
    app.add_option(
        "--without", without,
        "an optional actor absent from the start (repeatable; default: every actor present)");
}

namespace {
std::optional<int> to_int(std::string_view s) {
    int v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc{} || p != s.data() + s.size())
        return std::nullopt;
    return v;
}
} // namespace

Result<Scenario> ScenarioOptions::scenario(const Job& job) const {
    Scenario s = full_scenario(job);
    // a level given twice the same way is a mistake (as a repeated --max-failures
    // is), not the last one winning: `--level H=1 --level H=2`, `--level 1 --level 2`
    std::vector<std::string> given(job.actor_count() + 1);
    for (const auto& l : levels) {
        auto eq = l.find('=');
        std::size_t slot = job.actor_count(); // a bare N: every human
        if (eq != std::string::npos) {
            auto a = job.find_actor(l.substr(0, eq));
            if (!a)
                continue; // named below
            slot = *a;
        }
        if (!given[slot].empty())
            return InputError{"--level " + l + ": " +
                              (slot == job.actor_count()
                                   ? std::string("every human's level")
                                   : job.actor(static_cast<ActorId>(slot)).name + "'s level") +
                              " is already given (--level " + given[slot] + ")"};
        given[slot] = l;
    }
    for (const auto& l : levels) {
        auto eq = l.find('=');
        std::vector<ActorId> who;
        std::string value = l;
        if (eq == std::string::npos) {
            who = job.humans();
        } else {
            auto a = job.find_actor(l.substr(0, eq));
            if (!a || job.actor(*a).kind != ActorKind::human)
                return InputError{"--level " + l + ": '" + l.substr(0, eq) +
                                  "' is not a human of the job"};
            who.push_back(*a);
            value = l.substr(eq + 1);
        }
        auto level = to_int(value);
        if (!level)
            return InputError{"--level " + l + ": '" + value + "' is not a whole number"};
        for (ActorId a : who) {
            const Actor& actor = job.actor(a);
            if (*level < actor.min_level || *level > actor.max_level)
                return InputError{"--level " + l + ": " + actor.name + "'s levels are " +
                                  std::to_string(actor.min_level) + ".." +
                                  std::to_string(actor.max_level)};
            s.level[a] = *level;
        }
    }
    for (const auto& w : without) {
        auto a = job.find_actor(w);
        if (!a)
            return InputError{"--without " + w + ": no such actor"};
        if (!job.actor(*a).optional)
            return InputError{"--without " + w + ": " + w +
                              " is not optional, so every scenario has it"};
        s.present[*a] = false;
    }
    // a level for someone who is not there: one of the two options is a mistake
    for (const auto& l : levels)
        if (auto eq = l.find('='); eq != std::string::npos)
            if (auto a = job.find_actor(l.substr(0, eq)); a && !s.present[*a])
                return InputError{"--level " + l + ": " + job.actor(*a).name +
                                  " is absent (--without " + job.actor(*a).name +
                                  "): give one of the two"};
    return s;
}

JobAndScenario load_job_and_scenario(const std::string& file, const ScenarioOptions& options,
                                     std::ostream& err, std::ostream* json) {
    JobAndScenario out;
    LoadedJob loaded = load_job(file, err, json);
    if (!loaded.job) {
        out.exit = loaded.exit;
        return out;
    }
    auto sc = options.scenario(*loaded.job);
    if (!sc.ok()) {
        err << "hrcplan: " << sc.error().message << "\n";
        out.exit = usage;
        return out;
    }
    out.job = std::move(loaded.job);
    out.scenario = sc.value();
    return out;
}

bool names_task_or_copy(const Job& job, std::string_view name) {
    auto segment = [&]() {
        auto dot = name.find('.');
        std::string_view s = name.substr(0, dot);
        name = dot == std::string_view::npos ? std::string_view() : name.substr(dot + 1);
        return s;
    };
    bool more = name.find('.') != std::string_view::npos;
    auto t = job.find(segment());
    if (!t)
        return false;
    while (more) {
        std::string_view kind = segment();
        if (name.empty())
            return false;
        BlockId b = no_block;
        std::string_view number;
        if (kind.starts_with("restore")) {
            b = job.restore_block(*t);
            number = kind.substr(7);
        } else if (kind.starts_with("correct")) {
            b = job.correct_block(*t);
            number = kind.substr(7);
        }
        if (b == no_block || number.empty() || number.front() == '0' ||
            number.find_first_not_of("0123456789") != std::string_view::npos)
            return false;
        more = name.find('.') != std::string_view::npos;
        std::string_view local = segment();
        const Block& blk = job.block(b);
        std::optional<TaskId> found;
        for (TaskId x = blk.first; x < blk.first + blk.count && !found; ++x)
            if (job.id(x) == local)
                found = x;
        if (!found)
            return false;
        t = found;
    }
    return true;
}

CLI::Validator finite_in(double lo, double hi) {
    return CLI::Validator(
        [lo, hi](std::string& text) -> std::string {
            double v = 0;
            auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
            if (ec != std::errc{} || p != text.data() + text.size() || !std::isfinite(v) ||
                v < lo || v > hi)
                return "'" + text + "' is not a number from " + format_number(lo) + " to " +
                       format_number(hi);
            return {};
        },
        "NUMBER in [" + format_number(lo) + ", " + format_number(hi) + "]");
}

CLI::Validator whole_in(long long lo, long long hi) {
    return CLI::Validator(
        [lo, hi](std::string& text) -> std::string {
            long long v = 0;
            const char* begin = text.data();
            const char* end = text.data() + text.size();
            bool digits =
                !text.empty() &&
                text.find_first_not_of("0123456789", text[0] == '-' ? 1 : 0) == std::string::npos &&
                text != "-";
            auto [p, ec] = std::from_chars(begin, end, v);
            if (!digits || ec != std::errc{} || p != end || v < lo || v > hi)
                return "'" + text + "' is not a whole number from " + std::to_string(lo) + " to " +
                       std::to_string(hi) + " (in decimal)";
            return {};
        },
        "INT in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

CLI::Validator non_empty_path() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            return text.empty() ? std::string("an empty path") : std::string();
        },
        "PATH");
}

std::string format_number(double d) {
    char buf[64];
    if (!std::isfinite(d) || std::fabs(d) >= 1e15) {
        auto [end, ec] = std::to_chars(buf, buf + sizeof buf, d);
        return std::string(buf, end);
    }
    // times are counted in thousandths: print those, in full, without the floating
    // point's noise (0.0009999275 is 0.001; 3e+06 is 3000000)
    double rounded = std::round(d * 1000) / 1000;
    if (rounded == 0)
        rounded = 0; // no "-0"
    auto [end, ec] = std::to_chars(buf, buf + sizeof buf, rounded, std::chars_format::fixed, 3);
    std::string text(buf, end);
    while (text.back() == '0')
        text.pop_back();
    if (text.back() == '.')
        text.pop_back();
    return text;
}

} // namespace hrcplan::cli
