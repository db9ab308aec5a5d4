// hrcplan export FILE --format promela|dot|svg|smt2: the job for SPIN, Graphviz
// (or a picture through it, coloured by a run with --trace) or Z3.
#include "cli/commands.hpp"
#include "cli/output_file.hpp"
#include "cli/pictures.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"
#include "cli/verify_report.hpp"

#include <hrcplan/runtime/digest.hpp>
#include <hrcplan/runtime/journal.hpp>
#include <hrcplan/runtime/json.hpp>
#include <hrcplan/verify/spin.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <set>
#include <sstream>

namespace hrcplan::cli {

namespace {

// a journal of `hrcplan run --journal` starts with its header line {"journal":1,...}
bool is_journal(const std::string& text) {
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        auto first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos)
            continue;
        auto j = runtime::parse_json(line);
        return !j.is_discarded() && j.is_object() && j.contains("journal");
    }
    return false;
}

struct Export : Command {
    std::string file, format = "promela", output, trace, direction; // direction: empty is auto
    int max_failures = 2;
    bool no_loss = false;
    ScenarioOptions scenario;

    int run(std::ostream& out, std::ostream& err) override {
        // the file says what it holds: a name with another format's extension is refused
        if (!output.empty()) {
            const std::vector<std::string> extensions =
                format == "svg"    ? std::vector<std::string>{"svg"}
                : format == "dot"  ? std::vector<std::string>{"dot", "gv"}
                : format == "smt2" ? std::vector<std::string>{"smt2", "smt"}
                                   : std::vector<std::string>{"pml", "prom", "promela"};
            // svg: its own extension only; a text format: any name but another format's
            static const std::set<std::string> formats{"svg", "dot",  "gv",      "smt2", "smt",
                                                       "pml", "prom", "promela", "png",  "pdf",
                                                       "jpg", "jpeg", "html",    "htm",  "json"};
            std::string ext = std::filesystem::path(output).extension().string();
            for (auto& c : ext)
                c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
            if (format == "svg" || (ext.size() > 1 && formats.count(ext.substr(1))))
                if (auto why = wrong_extension("-o", output, extensions)) {
                    err << "hrcplan: " << *why << "\n";
                    return usage;
                }
        }
        const bool graph = format == "dot" || format == "svg";
        if (!graph && (!trace.empty() || !direction.empty())) {
            err << "hrcplan: " << (trace.empty() ? "--direction" : "--trace")
                << " is for --format dot or svg, not " << format << "\n";
            return usage;
        }
        if (trace == "-" && file == "-") {
            err << "hrcplan: the job and the trace cannot both be standard input\n";
            return usage;
        }
        LoadedJob loaded = load_job(file, err);
        if (!loaded.job)
            return loaded.exit;
        const Job& job = *loaded.job;
        std::string text;
        bool one = !scenario.levels.empty() || !scenario.without.empty();
        std::optional<Scenario> sc;
        if (one || format == "smt2") {
            auto s = scenario.scenario(job);
            if (!s.ok()) {
                err << "hrcplan: " << s.error().message << "\n";
                return usage;
            }
            sc = s.value();
        }
        if (format == "promela") {
            if (auto why = verify::promela_unsupported(job, max_failures)) {
                err << "hrcplan: cannot export " << file << " to Promela: " << *why << "\n";
                return failed;
            }
            verify::PromelaOptions o;
            o.max_failures = max_failures;
            o.actor_loss = !no_loss;
            if (one)
                o.scenario = sc;
            text = verify::export_promela(job, o);
        } else if (format == "dot" || format == "svg") {
            verify::DotOptions o;
            o.direction = direction == "lr"   ? verify::DotOptions::Direction::left_right
                          : direction == "tb" ? verify::DotOptions::Direction::top_bottom
                                              : verify::DotOptions::Direction::automatic;
            if (!trace.empty()) {
                std::string why;
                auto t = read_file(trace, why);
                if (!t) {
                    err << "hrcplan: cannot read " << display_name(trace) << ": " << why << "\n";
                    return usage;
                }
                if (is_journal(*t)) {
                    // a journal holds what was observed: replayed through the core from its
                    // scenario, it gives every task's fate (started, discarded, abandoned,
                    // recovery)
                    runtime::JournalRead jr =
                        runtime::read_journal(job, runtime::sha256_hex(loaded.text), *t);
                    if (!jr.error.empty()) {
                        err << display_name(trace) << ":" << jr.error_line
                            << ":1: error: " << jr.error << "\n";
                        return failed;
                    }
                    std::vector<Event> events;
                    for (const auto& e : jr.entries)
                        events.push_back(e.event);
                    std::optional<std::string> end;
                    o.marks = marks_from_events(job, jr.scenario, jr.max_failures, events, end);
                    if (end && end->rfind("event ", 0) == 0) {
                        err << display_name(trace) << ": error: " << *end << "\n";
                        return failed;
                    }
                } else {
                    auto marks = marks_from_trace(job, display_name(trace), *t, err);
                    if (!marks)
                        return failed;
                    o.marks = std::move(*marks);
                }
            }
            text = verify::export_dot(job, o);
            if (format == "svg") {
                std::string why;
                auto svg = graphviz_svg(text, why);
                if (!svg) {
                    // the job is fine; the picture cannot be drawn: not "errors in the job"
                    err << "hrcplan: " << why << "\n";
                    return usage;
                }
                text = *svg;
            }
        } else {
            verify::ScheduleOptions o;
            o.smt2 = true;
            text = verify::z3_schedule(job, *sc, o).smt2;
        }
        if (output.empty()) {
            out << text;
            return ok;
        }
        if (auto why = write_output(output, text); !why.empty()) {
            err << "hrcplan: " << why << "\n";
            return usage;
        }
        return ok;
    }
};

} // namespace

std::unique_ptr<Command> add_export(CLI::App& app) {
    auto cmd = std::make_unique<Export>();
    cmd->app = app.add_subcommand(
        "export",
        "The job as a Promela model (SPIN), a Graphviz graph, an SVG picture or an SMT-LIB query");
    cmd->app->add_option("file", cmd->file, "job file (- reads standard input)")->required();
    cmd->app
        ->add_option("--format", cmd->format,
                     "promela (default), dot, svg (through Graphviz) or smt2")
        ->check(CLI::IsMember({"promela", "dot", "svg", "smt2"}));
    cmd->app
        ->add_option(
            "--trace", cmd->trace,
            "dot, svg: colour each task by what happened to it in TRACE (simulate --json, a run's "
            "output or journal, or replay's START END ACTOR TASK lines)")
        ->check(non_empty_path());
    cmd->app
        ->add_option(
            "--direction", cmd->direction,
            "dot, svg: lr (left to right), tb (top to bottom) or auto (default: left to right "
            "while the "
            "longest precedence chain is at most 8 tasks or no longer than the widest rank)")
        ->check(CLI::IsMember({"auto", "lr", "tb"}));
    cmd->app->add_option("-o,--output", cmd->output, "write to PATH instead of standard output")
        ->check(non_empty_path());
    cmd->app
        ->add_option("--max-failures", cmd->max_failures,
                     "promela: K, failures and losses of one run (default 2)")
        ->check(whole_in(0, 8));
    cmd->app->add_flag("--no-actor-loss", cmd->no_loss,
                       "promela: optional actors stay (default: they may be lost)");
    cmd->scenario.add_to(*cmd->app);
    return cmd;
}

} // namespace hrcplan::cli
