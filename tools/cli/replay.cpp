// hrcplan replay FILE TRACE: checks an alternative schedule against the job and
// reports the first rule it breaks. The trace is the JSON lines `simulate --json`
// writes, or plain lines `START END ACTOR TASK` (`#` starts a comment). Both the
// core's direct check and Z3 judge it; they must agree.
#include "cli/commands.hpp"
#include "cli/output_file.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"
#include "cli/trace.hpp"

#include <hrcplan/runtime/journal.hpp>
#include <hrcplan/runtime/json.hpp>
#include <hrcplan/verify/replay.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>

namespace hrcplan::cli {

namespace {

// Splits on blanks, keeping each word's byte offset in the line.
std::vector<std::pair<std::string, std::size_t>> words(std::string_view line) {
    std::vector<std::pair<std::string, std::size_t>> out;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r'))
            ++i;
        std::size_t from = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r')
            ++i;
        if (i > from)
            out.emplace_back(std::string(line.substr(from, i - from)), from);
    }
    return out;
}

std::optional<double> number(const std::string& w) {
    try {
        std::size_t used = 0;
        double v = std::stod(w, &used);
        if (used != w.size() || !(v >= 0) || v > 1e12)
            return std::nullopt;
        return v;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

// Times are counted in thousandths, as durations are (docs/cli.md): a time with a
// finer part would be rounded by both checkers, and a trace that breaks a rule by
// less than a thousandth would pass (issue 24's review: F at 0.9996 after A ending
// at 1).
bool whole_thousandths(double v) {
    const double k = v * 1000;
    return std::abs(k - std::round(k)) <= 1e-6 * std::max(1.0, std::abs(k));
}

std::string thousandths_error(double v) {
    std::ostringstream o;
    o.precision(12); // as written, not rounded to thousandths
    o << v;
    return "the time " + o.str() +
           " is not a whole number of thousandths (times are counted in thousandths, as "
           "durations are)";
}

} // namespace

ReadTrace read_trace(const Job& job, const std::string& text) {
    ReadTrace r;
    LineIndex index(text);
    std::map<TaskId, std::size_t> seen_at;     // task -> line of its entry
    std::map<TaskId, verify::TraceEntry> open; // JSON: started, not yet ended
    std::map<TaskId, std::size_t> start_offset;
    auto at = [&](std::size_t offset) { return index.position(offset); };
    auto add = [&](verify::TraceEntry e, std::size_t offset) {
        if (auto it = seen_at.find(e.task); it != seen_at.end()) {
            r.diagnostics.error("trace-repeat",
                                std::string(job.id(e.task)) +
                                    " is in the trace twice (first at line " +
                                    std::to_string(it->second) +
                                    "); replay checks nominal schedules, where each task "
                                    "runs once",
                                at(offset));
            return;
        }
        seen_at[e.task] = e.line;
        r.entries.push_back(e);
    };
    std::size_t begin = 0;
    std::uint32_t line_no = 0;
    while (begin <= text.size()) {
        std::size_t end = text.find('\n', begin);
        if (end == std::string::npos)
            end = text.size();
        std::string_view line(text.data() + begin, end - begin);
        ++line_no;
        std::size_t first = line.find_first_not_of(" \t\r");
        if (first != std::string_view::npos && line[first] != '#') {
            if (r.diagnostics.error_count() >= 20)
                break;
            if (line[first] == '{') {
                // bounded: no recursion over the line's depth, no key twice, no NUL
                std::string why_not;
                nlohmann::json j = runtime::parse_json(line, &why_not);
                auto str = [&](const char* key) {
                    return j.contains(key) && j[key].is_string() ? j[key].get<std::string>()
                                                                 : std::string();
                };
                std::string event = j.is_object() ? str("event") : std::string();
                if (j.is_discarded() || !j.is_object()) {
                    r.diagnostics.error("trace-syntax",
                                        j.is_discarded() && !why_not.empty()
                                            ? "not a JSON object: " + why_not
                                            : "not a JSON object",
                                        at(begin + first));
                } else if (event == "scenario") {
                    auto s = runtime::scenario_from_json(
                        job, j.value("present", nlohmann::json()),
                        j.value("levels", nlohmann::json::object()), false);
                    if (s.ok())
                        r.scenario = s.value();
                    else
                        r.diagnostics.error("trace-scenario",
                                            "the scenario line: " + s.error().message,
                                            at(begin + first));
                } else if (event == "start" || event == "succeeded" || event == "abandoned") {
                    auto t = job.find(str("task"));
                    bool timed =
                        j.contains("time") && j["time"].is_number() && j["time"].get<double>() >= 0;
                    if (timed && !whole_thousandths(j["time"].get<double>())) {
                        r.diagnostics.error("trace-syntax",
                                            thousandths_error(j["time"].get<double>()),
                                            at(begin + first));
                    } else if (!t || !timed) {
                        r.diagnostics.error(
                            "trace-task",
                            !timed ? "the event has no time"
                                   : "the job has no top-level task '" + str("task") + "'" +
                                         (str("task").find('.') != std::string::npos
                                              ? " (recovery tasks run only after failures; replay "
                                                "checks nominal schedules)"
                                              : ""),
                            at(begin + first));
                    } else if (event == "start") {
                        auto a = job.find_actor(str("actor"));
                        if (!a)
                            r.diagnostics.error("trace-actor",
                                                "the job has no actor '" + str("actor") + "'",
                                                at(begin + first));
                        else {
                            open[*t] = {*t, *a, j["time"].get<double>(), 0, line_no};
                            start_offset[*t] = begin + first;
                        }
                    } else if (auto it = open.find(*t); it == open.end()) {
                        r.diagnostics.error(
                            "trace-order",
                            str("task") + (event == "abandoned" ? " is abandoned" : " succeeds") +
                                " without having started",
                            at(begin + first));
                    } else {
                        verify::TraceEntry e = it->second;
                        e.end = j["time"].get<double>();
                        e.abandoned = event == "abandoned";
                        open.erase(it);
                        add(e, begin + first);
                    }
                } else if (event == "failed" || event == "recovery" || event == "actor_lost" ||
                           event == "actor_joined") {
                    r.diagnostics.error("trace-unsupported",
                                        "a '" + event +
                                            "' event: replay checks nominal schedules (every task "
                                            "runs once and succeeds, every actor stays)",
                                        at(begin + first));
                }
                // choice, discarded, finished, summary and unknown events say nothing about the
                // schedule
            } else {
                auto w = words(line);
                const bool abandoned = w.size() == 5 && w[4].first == "abandoned";
                if (w.size() != 4 && !abandoned) {
                    r.diagnostics.error("trace-syntax", "expected START END ACTOR TASK [abandoned]",
                                        at(begin + first));
                } else {
                    auto s = number(w[0].first), e = number(w[1].first);
                    auto a = job.find_actor(w[2].first);
                    auto t = job.find(w[3].first);
                    if (!s)
                        r.diagnostics.error("trace-syntax", "the start must be a number >= 0",
                                            at(begin + w[0].second));
                    else if (!e || *e < *s)
                        r.diagnostics.error("trace-syntax", "the end must be a number >= the start",
                                            at(begin + w[1].second));
                    else if (!whole_thousandths(*s))
                        r.diagnostics.error("trace-syntax", thousandths_error(*s),
                                            at(begin + w[0].second));
                    else if (!whole_thousandths(*e))
                        r.diagnostics.error("trace-syntax", thousandths_error(*e),
                                            at(begin + w[1].second));
                    else if (!a)
                        r.diagnostics.error("trace-actor",
                                            "the job has no actor '" + w[2].first + "'",
                                            at(begin + w[2].second));
                    else if (!t)
                        r.diagnostics.error("trace-task",
                                            "the job has no top-level task '" + w[3].first + "'",
                                            at(begin + w[3].second));
                    else
                        add({*t, *a, *s, *e, line_no, abandoned}, begin + first);
                }
            }
        }
        begin = end + 1;
    }
    for (const auto& [t, e] : open)
        r.diagnostics.error("trace-order", std::string(job.id(t)) + " starts but never ends",
                            at(start_offset[t]));
    return r;
}

namespace {

std::string json_rule(const verify::Violation& v) {
    return verify::to_string(v.rule);
}

struct Replay : Command {
    std::string file, trace_file, smt2_path;
    ScenarioOptions scenario;
    bool json = false, all = false;

    int run(std::ostream& out, std::ostream& err) override {
        if (file == "-" && trace_file == "-") {
            err << "hrcplan: the job and the trace cannot both be standard input\n";
            return usage;
        }
        LoadedJob loaded = load_job(file, err, json ? &out : nullptr);
        if (!loaded.job)
            return loaded.exit;
        const Job& job = *loaded.job;
        std::string why;
        auto text = read_file(trace_file, why);
        if (!text) {
            err << "hrcplan: cannot read " << display_name(trace_file) << ": " << why << "\n";
            return usage;
        }
        ReadTrace trace = read_trace(job, *text);
        if (trace.diagnostics.has_errors()) {
            err << render(trace.diagnostics, display_name(trace_file), *text);
            if (json) { // still JSON: the trace's errors, as check --json gives them
                nlohmann::json errors = nlohmann::json::array();
                for (const auto& d : trace.diagnostics.items())
                    errors.push_back({{"file", display_name(trace_file)},
                                      {"line", d.pos.line},
                                      {"column", d.pos.column},
                                      {"severity", std::string(to_string(d.severity))},
                                      {"code", d.code},
                                      {"message", d.message}});
                out << nlohmann::json{{"valid", false}, {"malformed", true}, {"errors", errors}}
                           .dump(2)
                    << "\n";
            }
            return failed;
        }
        // the scenario: the options, else the trace's own, else every actor at the top level
        Scenario sc = trace.scenario.value_or(full_scenario(job));
        if (!scenario.levels.empty() || !scenario.without.empty()) {
            auto s = scenario.scenario(job);
            if (!s.ok()) {
                err << "hrcplan: " << s.error().message << "\n";
                return usage;
            }
            sc = s.value();
        }
        verify::TraceVerdict direct = verify::check_trace(job, sc, trace.entries);
        verify::TraceVerdict z3 =
            verify::z3_check_trace(job, sc, trace.entries, !smt2_path.empty());
        if (!smt2_path.empty()) {
            const std::string why_not = write_output(smt2_path, z3.smt2 + "(check-sat)\n");
            if (!why_not.empty()) {
                err << "hrcplan: " << why_not << "\n";
                return usage;
            }
        }
        auto rules = [](const verify::TraceVerdict& v) {
            std::vector<std::pair<verify::Rule, std::vector<TaskId>>> r;
            for (const auto& x : v.violations)
                r.emplace_back(x.rule, x.tasks);
            return r;
        };
        if (rules(direct) != rules(z3)) {
            err << "hrcplan: internal error: the core and Z3 judge this trace differently (core: "
                << (direct.valid() ? "valid" : direct.first()->message)
                << "; Z3: " << (z3.valid() ? "valid" : z3.first()->message)
                << "); please report it\n";
            return internal;
        }
        std::map<TaskId, std::size_t> line_of;
        double makespan = 0;
        for (const auto& e : trace.entries) {
            line_of[e.task] = e.line;
            makespan = std::max(makespan, e.end);
        }
        if (json) {
            nlohmann::json vs = nlohmann::json::array();
            for (const auto& v : direct.violations) {
                nlohmann::json tasks = nlohmann::json::array();
                for (TaskId t : v.tasks)
                    tasks.push_back(std::string(job.id(t)));
                nlohmann::json j{{"rule", json_rule(v)}, {"tasks", tasks}, {"message", v.message}};
                if (v.rule != verify::Rule::final_missing)
                    j["time"] = v.time;
                if (line_of.count(v.tasks.front()))
                    j["line"] = line_of[v.tasks.front()];
                vs.push_back(j);
            }
            out << nlohmann::json{{"valid", direct.valid()},
                                  {"scenario", describe(job, sc)},
                                  {"tasks", trace.entries.size()},
                                  {"makespan", makespan},
                                  {"violations", vs},
                                  {"engines", {"core", "z3"}}}
                       .dump(2)
                << "\n";
            return direct.valid() ? ok : failed;
        }
        if (direct.valid()) {
            out << display_name(trace_file) << ": valid for " << display_name(file) << ": "
                << trace.entries.size() << " tasks, makespan " << format_number(makespan)
                << ", scenario " << describe(job, sc) << " (the core and Z3 agree)\n";
            return ok;
        }
        // the broken rules are diagnostics: stderr, as every command's findings
        std::size_t shown = all ? direct.violations.size() : 1;
        for (std::size_t i = 0; i < shown; ++i) {
            const auto& v = direct.violations[i];
            err << display_name(trace_file);
            if (line_of.count(v.tasks.front()))
                err << ":" << line_of[v.tasks.front()];
            err << ": error: [" << json_rule(v) << "] " << v.message << "\n";
        }
        if (direct.violations.size() > shown)
            err << "(" << direct.violations.size() - shown
                << " more broken rules; --all lists them)\n";
        err << display_name(trace_file) << ": invalid for " << display_name(file) << " in scenario "
            << describe(job, sc) << " (the core and Z3 agree)\n";
        return failed;
    }
};

} // namespace

std::unique_ptr<Command> add_replay(CLI::App& app) {
    auto cmd = std::make_unique<Replay>();
    cmd->app =
        app.add_subcommand("replay", "Check an alternative schedule (a trace) against the job");
    cmd->app->add_option("file", cmd->file, "job file (- reads standard input)")->required();
    cmd->app
        ->add_option("trace", cmd->trace_file,
                     "the schedule: JSON lines from `simulate --json`, or lines START END ACTOR "
                     "TASK (- reads standard input)")
        ->required();
    cmd->scenario.add_to(*cmd->app);
    // replay's scenario defaults to the trace's own
    cmd->app->get_option("--level")->description(
        "operator level: N for every human, or HUMAN=N (repeatable; default: the trace's own "
        "scenario line, else "
        "every human at the top of its levels)");
    cmd->app->get_option("--without")
        ->description("an optional actor absent from the start (repeatable; default: the trace's "
                      "own scenario line, else every "
                      "actor present)");
    cmd->app->add_flag("--json", cmd->json, "write the verdict as JSON");
    cmd->app->add_flag("--all", cmd->all, "list every broken rule, not only the first");
    cmd->app->add_option("--smt2", cmd->smt2_path, "write the SMT-LIB text of Z3's query to PATH")
        ->check(non_empty_path());
    return cmd;
}

} // namespace hrcplan::cli
