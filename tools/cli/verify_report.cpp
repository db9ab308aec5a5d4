// verify --html: the deployment review page.
#include "cli/verify_report.hpp"

#include "cli/driver.hpp"
#include "cli/pictures.hpp"
#include "cli/scenario_options.hpp"

#include <hrcplan/run.hpp>
#include <hrcplan/scheduler.hpp>
#include <hrcplan/version.hpp>

#include <chrono>
#include <ctime>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

namespace hrcplan::cli {

namespace {

std::string h(std::string_view s) {
    return xml_escape(s);
}

std::string fixed(double v, int digits) {
    std::ostringstream o;
    o << std::fixed << std::setprecision(digits) << v;
    return o.str();
}

std::string megabytes(std::size_t bytes) {
    return fixed(static_cast<double>(bytes) / 1e6, 1) + " MB";
}

// Graphviz's SVG without its XML prologue, to sit inside the page
std::string inline_svg(const std::string& dot) {
    std::string why;
    auto svg = graphviz_svg(dot, why);
    if (!svg)
        return "<p class=\"warn\">" + h(why) + "</p>";
    auto at = svg->find("<svg");
    return at == std::string::npos ? *svg : svg->substr(at);
}

// a graph with pan (scroll bars, and a box the reader can resize) and zoom without
// a script: links to #ID-z1 (100 %) and #ID-z2 (200 %) select a CSS :target rule;
// the plain page (or #ID-z0) fits the graph to the width
std::string zoomable(const std::string& id, const std::string& svg, const std::string& graph_id) {
    std::ostringstream o;
    o << "<div class=\"zoom z0\" id=\"" << id << "-z0\"><div class=\"zoom z1\" id=\"" << id
      << "-z1\"><div class=\"zoom z2\" id=\"" << id
      << "-z2\">\n<p class=\"zoombar\">zoom: <a href=\"#" << id << "-z0\">fit</a> <a href=\"#" << id
      << "-z1\">100&nbsp;%</a> <a href=\"#" << id
      << "-z2\">200&nbsp;%</a> &middot; scroll to pan; drag the corner to enlarge</p>\n<div "
         "class=\"graph\""
      << (graph_id.empty() ? "" : " id=\"" + graph_id + "\"") << ">" << svg
      << "</div>\n</div></div></div>\n";
    return o.str();
}

struct Step {
    std::string event; ///< "(start)" for step 0
    std::vector<std::string> started, discarded, recovery;
    bool fits = true;
    std::string why; ///< when it does not fit
};

// the counterexample through the core, step by step, and as trace lines for the graph
std::vector<Step> replay(const Job& job, const verify::Counterexample& c, int max_failures,
                         TraceMarks& marks, std::optional<std::string>& end) {
    std::vector<Step> steps;
    auto run = hrcplan::replay(job, c.scenario, c.events, StartOptions{max_failures});
    if (!run.ok()) {
        end = run.error().message;
        return steps;
    }
    const State* before = &run.value().initial;
    for (const hrcplan::Step& move : run.value().steps) {
        const State& s = move.state;
        Step step{move.event ? describe(*move.event) : "(start)", {}, {}, {}, true, ""};
        // the event's own marks, in the words of the state it applied to
        if (move.event) {
            if (const auto* x = std::get_if<Succeeded>(&*move.event))
                marks.apply("succeeded", x->task);
            else if (const auto* f = std::get_if<Failed>(&*move.event))
                marks.apply("failed", f->task);
            else if (const auto* l = std::get_if<ActorLost>(&*move.event))
                // its running task fails restorably
                if (auto a = job.find_actor(l->actor); a && before->busy_with(*a) != no_node)
                    marks.apply("failed", std::string(node_name(*before, before->busy_with(*a))));
        }
        for (const Effect& e : move.effects) {
            std::string task =
                e.task == no_node ? std::string() : std::string(node_name(s, e.task));
            switch (e.kind) {
            case EffectKind::recovered:
                step.recovery.push_back(task);
                marks.apply("recovery", task);
                break;
            case EffectKind::discarded:
                step.discarded.push_back(task);
                marks.apply("discarded", task);
                break;
            case EffectKind::abandoned:
                step.started.push_back(task + " abandoned by " + s.job().actor(e.actor).name);
                marks.apply("abandoned", task);
                break;
            case EffectKind::started:
                step.started.push_back(task + " on " + s.job().actor(e.actor).name);
                marks.apply("start", task);
                break;
            default:
                break;
            }
        }
        steps.push_back(std::move(step));
        before = &s;
    }
    if (const auto& r = run.value().refused)
        steps.push_back(Step{describe(r->event), {}, {}, {}, false, r->error.message});
    const State& last = run.value().last();
    if (finished(last))
        end = "the final task is done";
    else if (auto b = blocked(last))
        end = "blocked: " + *b;
    return steps;
}

const char* css = R"(
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; margin: 24px 32px; color: #1d1d1d; max-width: 1400px; }
h1 { font-size: 22px; margin: 0 0 4px 0; } h2 { font-size: 17px; margin: 28px 0 8px 0; border-bottom: 1px solid #ddd; padding-bottom: 4px; }
.meta { color: #555; font-size: 13px; }
.verdict { margin: 16px 0; padding: 12px 16px; border-radius: 6px; font-size: 16px; font-weight: bold; color: #fff; }
.verdict.ok { background: #2e7d32; } .verdict.failed { background: #c62828; } .verdict.unknown { background: #ef6c00; }
table { border-collapse: collapse; font-size: 13px; margin: 6px 0; }
th, td { border: 1px solid #d5d5d5; padding: 5px 9px; text-align: left; vertical-align: top; }
th { background: #f2f4f7; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
.holds { color: #1b5e20; font-weight: bold; } .fails { color: #b71c1c; font-weight: bold; } .unknown { color: #e65100; font-weight: bold; }
.graph { overflow: auto; max-height: 85vh; resize: both; border: 1px solid #e3e3e3; padding: 8px; background: #fff; }
.graph svg { max-width: 100%; height: auto; }
.zoombar { font-size: 12px; color: #555; margin: 4px 0; } .zoombar a { margin-right: 6px; }
.z1:target .graph svg, .z2:target .graph svg { max-width: none; }
.z2:target .graph svg { zoom: 2; }
ol.timeline { list-style: none; padding: 0; margin: 8px 0; display: flex; flex-wrap: wrap; gap: 10px; }
ol.timeline li { border: 1px solid #c9d3e0; border-left: 5px solid #5b7db1; border-radius: 4px; padding: 6px 10px; min-width: 170px; background: #f8fafc; font-size: 12px; }
ol.timeline li.failed { border-left-color: #c62828; background: #fdf1f1; } ol.timeline li.lost { border-left-color: #ef6c00; background: #fff6ec; }
ol.timeline li.end { border-left-color: #b71c1c; background: #fbe9e9; font-weight: bold; }
ol.timeline .step { color: #777; font-size: 11px; } ol.timeline .event { font-weight: bold; font-size: 13px; margin: 2px 0; }
.cex { border: 1px solid #f0c4c4; border-radius: 6px; padding: 10px 14px; margin: 12px 0; }
.warn { color: #b71c1c; }
)";

} // namespace

std::map<std::string, verify::TaskMark> marks_from_events(const Job& job, const Scenario& scenario,
                                                          int max_failures,
                                                          const std::vector<Event>& events,
                                                          std::optional<std::string>& end) {
    TraceMarks marks(job);
    verify::Counterexample c;
    c.scenario = scenario;
    c.events = events;
    auto steps = replay(job, c, max_failures, marks, end);
    if (!steps.empty() && !steps.back().fits)
        end = "event " + std::to_string(steps.size() - 1) + " (" + steps.back().event +
              ") does not fit the job: " + steps.back().why;
    return marks.marks();
}

std::string verify_html(const Job& job, const verify::VerifyReport& r, const VerifyPage& page) {
    std::ostringstream o;
    std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    char when[64];
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    const std::string verdict_class = r.ok ? "ok" : !r.complete ? "unknown" : "failed";
    o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>hrcplan "
         "verify: "
      << h(job.name()) << "</title>\n<style>" << css << "</style>\n</head>\n<body>\n";
    // the job's own tasks, as check counts them (recovery templates are not)
    o << "<h1>Verification of " << h(job.name()) << "</h1>\n<div class=\"meta\">" << h(page.file)
      << " &middot; "
      << "<span id=\"task-count\">" << job.top_level_count() << " tasks</span>, "
      << job.actor_count() << " actors &middot; up to " << r.max_failures << " failures"
      << (r.actor_loss ? " or losses of optional actors" : "") << " a run &middot; hrcplan verify, "
      << when << "</div>\n";
    // what an audit needs to tie the page to the file and the tool
    o << "<table id=\"provenance\" class=\"meta\">\n<tr><th>hrcplan</th><td id=\"version\">"
      << h(HRCPLAN_VERSION) << "</td></tr>\n<tr><th>job file SHA-256</th><td id=\"sha256\"><code>"
      << h(page.sha256) << "</code></td></tr>\n<tr><th>date</th><td id=\"date\">" << when
      << "</td></tr>\n<tr><th>options</th><td id=\"options\"><code>" << h(page.options)
      << "</code></td></tr>\n</table>\n";
    o << "<div id=\"verdict\" class=\"verdict " << verdict_class
      << "\">verdict: " << h(page.verdict) << "</div>\n";
    if (r.static_errors)
        o << "<p class=\"warn\">hrcplan check reports " << r.static_errors
          << " error(s) in this job; the runs below show what they do.</p>\n";

    // the single points of failure marked in the graph (a thick purple border), and
    // the tasks of the minimal failure sets (a dashed orange one, with their set numbers)
    std::map<TaskId, std::vector<std::size_t>> in_sets; // task -> the numbers of its sets
    {
        std::size_t number = 0;
        for (const auto& fs : r.failure_sets)
            for (const auto& set : fs.sets) {
                ++number;
                for (const auto& a : set.atoms)
                    if (a.task != no_task &&
                        (in_sets[a.task].empty() || in_sets[a.task].back() != number))
                        in_sets[a.task].push_back(number);
            }
    }
    auto set_list = [&](TaskId t) {
        auto it = in_sets.find(t);
        if (it == in_sets.end())
            return std::string();
        const auto& sets = it->second;
        std::string list = sets.size() == 1 ? "failure set" : "failure sets";
        for (std::size_t k = 0; k < sets.size() && k < 6; ++k)
            list += (k ? ", " : " ") + std::to_string(sets[k]);
        return list + (sets.size() > 6 ? ", ..." : "");
    };
    verify::DotOptions marked_options;
    if (!r.single_points.empty())
        marked_options.extra_legend.push_back(
            {"single point of failure", "fillcolor=\"#ffffff\", color=\"#8e24aa\", penwidth=4"});
    if (!in_sets.empty())
        marked_options.extra_legend.push_back({"in a failure set (its numbers)",
                                               "fillcolor=\"#ffffff\", color=\"#ef6c00\", "
                                               "penwidth=3, style=\"rounded,filled,dashed\""});
    std::string dot = verify::export_dot(job, marked_options);
    if (dot.rfind('}') != std::string::npos) {
        std::set<TaskId> spof;
        std::string marks;
        for (const auto& p : r.single_points)
            if (spof.insert(p.task).second) {
                const std::string sets = set_list(p.task);
                marks += "  \"" + job.qualified_id(p.task) +
                         "\" [color=\"#8e24aa\", penwidth=4, class=\"spof\", xlabel=\"single point "
                         "of failure" +
                         (sets.empty() ? "" : "; " + sets) + "\", fontcolor=\"#8e24aa\"];\n";
            }
        for (const auto& [t, sets] : in_sets)
            if (!spof.count(t))
                marks += "  \"" + job.qualified_id(t) +
                         "\" [color=\"#ef6c00\", penwidth=3, style=\"rounded,filled,dashed\", "
                         "class=\"failure-set\", "
                         "xlabel=\"" +
                         set_list(t) + "\", fontcolor=\"#bf360c\"];\n";
        dot.insert(dot.rfind('}'), marks);
    }
    o << "<h2>The job</h2>\n" << zoomable("job", inline_svg(dot), "job-graph");

    // scenarios by engine
    o << "<h2>Scenarios by engine</h2>\n<table id=\"engines\">\n<tr><th>scenario</th>";
    const auto& engines =
        r.scenarios.empty() ? std::vector<verify::EngineResult>{} : r.scenarios.front().engines;
    for (const auto& e : engines)
        o << "<th>" << h(verify::to_string(e.engine))
          << ": verdict</th><th>states</th><th>time</th><th>memory</th>";
    o << "</tr>\n";
    for (const auto& row : r.scenarios) {
        o << "<tr><td>" << h(describe(job, row.scenario)) << "</td>";
        for (const auto& e : row.engines) {
            std::string v =
                !e.complete ? "<span class=\"unknown\">incomplete</span>"
                : e.holds   ? "<span class=\"holds\">all hold</span>"
                            : "<span class=\"fails\">fails " +
                                std::string(e.counterexample
                                                ? verify::to_string(e.counterexample->property)
                                                : "?") +
                                "</span>";
            o << "<td>" << v << "</td><td class=\"num\">" << e.states << "</td><td class=\"num\">"
              << fixed(e.seconds, 3) << " s</td><td class=\"num\">" << megabytes(e.memory_bytes)
              << "</td>";
        }
        o << "</tr>\n";
    }
    o << "</table>\n";
    if (r.spin) {
        const auto& s = *r.spin;
        o << "<p>SPIN checks every scenario in one model (the environment picks the "
             "scenario).</p>\n"
          << "<table id=\"spin\"><tr><th>SPIN verdict</th><th>states "
             "stored</th><th>matched</th><th>transitions</th>"
             "<th>depth</th><th>search</th><th>compile</th><th>memory</th><th>states = explorer + "
             "2</th></tr>\n<tr><td>"
          << (!s.complete ? "<span class=\"unknown\">incomplete</span>"
              : s.holds
                  ? "<span class=\"holds\">all hold</span>"
                  : "<span class=\"fails\">fails " +
                        std::string(s.counterexample ? verify::to_string(s.counterexample->property)
                                                     : "?") +
                        "</span>")
          << "</td><td class=\"num\">" << s.states << "</td><td class=\"num\">" << s.matched
          << "</td><td class=\"num\">" << s.transitions << "</td><td class=\"num\">" << s.depth
          << "</td><td class=\"num\">" << fixed(s.seconds, 2) << " s</td><td class=\"num\">"
          << fixed(s.compile_seconds, 2) << " s</td><td class=\"num\">" << megabytes(s.memory_bytes)
          << "</td><td>"
          << (r.states_compared
                  ? (r.states_agree ? "yes (" : "NO (") + std::to_string(r.explored) + " + 2)"
                  : std::string("n/a"))
          << "</td></tr></table>\n";
        if (!s.note.empty())
            o << "<p class=\"warn\">" << h(s.note) << "</p>\n";
    }
    if (!r.engines_agree)
        o << "<p class=\"warn\"><b>The engines disagree: one of them is wrong.</b></p>\n";

    // scenarios by property
    const verify::Property props[] = {verify::Property::needed,     verify::Property::recovery,
                                      verify::Property::progress,   verify::Property::safety,
                                      verify::Property::level_rule, verify::Property::termination,
                                      verify::Property::resilience};
    o << "<h2>Scenarios by property</h2>\n<p class=\"meta\">&#10003; holds in every run; &#10007; "
         "fails (the "
         "counterexample below); &ndash; not established: the search stopped at the first "
         "violation.</p>\n"
      << "<table id=\"properties\"><tr><th>scenario</th>";
    for (auto p : props)
        o << "<th title=\"" << h(verify::describe(p)) << "\">" << verify::to_string(p) << "</th>";
    o << "</tr>\n";
    for (const auto& row : r.scenarios) {
        o << "<tr><td>" << h(describe(job, row.scenario)) << "</td>";
        bool complete = true;
        std::optional<verify::Property> failed;
        for (const auto& e : row.engines) {
            complete = complete && e.complete;
            if (e.counterexample && !failed)
                failed = e.counterexample->property;
        }
        // SPIN's one model: its search stops at the first violation, in some scenario
        if (r.spin) {
            complete = complete && r.spin->complete;
            if (!r.spin->holds) {
                const auto& c = r.spin->counterexample;
                if (c && describe(job, c->scenario) == describe(job, row.scenario) && !failed)
                    failed = c->property;
                else if (row.engines.empty())
                    complete = false; // not established for this scenario
            }
        }
        for (auto p : props) {
            if (failed && *failed == p)
                o << "<td class=\"fails\">&#10007;</td>";
            else if (failed || !complete)
                o << "<td class=\"unknown\">&ndash;</td>";
            else
                o << "<td class=\"holds\">&#10003;</td>";
        }
        o << "</tr>\n";
    }
    o << "</table>\n<table><tr><th>property</th><th>meaning</th></tr>\n";
    for (auto p : props)
        o << "<tr><td>" << verify::to_string(p) << "</td><td>" << h(verify::describe(p))
          << "</td></tr>\n";
    o << "</table>\n";

    // counterexamples
    struct Cex {
        std::string engine;
        const verify::Counterexample* c;
    };
    std::vector<Cex> cexes;
    for (const auto& row : r.scenarios)
        for (const auto& e : row.engines)
            if (e.counterexample)
                cexes.push_back({verify::to_string(e.engine), &*e.counterexample});
    if (r.spin && r.spin->counterexample)
        cexes.push_back({"spin (" + r.spin->failed_search + " search)", &*r.spin->counterexample});
    o << "<h2>Counterexamples</h2>\n";
    if (cexes.empty())
        o << "<p id=\"no-counterexample\">None: every property holds in every run the engines "
             "explored.</p>\n";
    int n = 0;
    for (const auto& [engine, c] : cexes) {
        TraceMarks marks(job);
        std::optional<std::string> end;
        auto steps = replay(job, *c, r.max_failures, marks, end);
        o << "<div class=\"cex\" id=\"cex" << n++ << "\"><p><b>" << h(engine) << "</b>, scenario "
          << h(describe(job, c->scenario)) << ": <span class=\"fails\">"
          << verify::to_string(c->property) << "</span> (" << h(verify::describe(c->property))
          << ") fails: " << h(c->message) << "</p>\n"
          << "<ol class=\"timeline\">\n";
        for (std::size_t i = 0; i < steps.size(); ++i) {
            const Step& s = steps[i];
            std::string cls = s.event.rfind("failed", 0) == 0       ? "failed"
                              : s.event.rfind("actor_lost", 0) == 0 ? "lost"
                                                                    : "";
            o << "<li class=\"" << cls << "\"><div class=\"step\">step " << i
              << "</div><div class=\"event\">" << h(s.event) << "</div>";
            if (!s.fits)
                o << "<div class=\"warn\">does not fit the core: " << h(s.why) << "</div>";
            if (!s.recovery.empty()) {
                o << "<div>recovery:";
                for (const auto& x : s.recovery)
                    o << " " << h(x);
                o << "</div>";
            }
            if (!s.discarded.empty()) {
                o << "<div>discarded:";
                for (const auto& x : s.discarded)
                    o << " " << h(x);
                o << "</div>";
            }
            o << "<div>started: ";
            if (s.started.empty())
                o << "&ndash;";
            for (std::size_t k = 0; k < s.started.size(); ++k)
                o << (k ? ", " : "") << h(s.started[k]);
            o << "</div></li>\n";
        }
        if (end)
            o << "<li class=\"end\"><div class=\"step\">end</div>" << h(*end) << "</li>\n";
        o << "</ol>\n";
        verify::DotOptions d;
        d.marks = marks.marks();
        o << zoomable("cex" + std::to_string(n - 1), inline_svg(verify::export_dot(job, d)), "");
        o << "</div>\n";
    }

    o << "<h2>Single points of failure</h2>\n";
    if (r.single_points.empty() && !r.single_points_complete)
        o << "<p id=\"spof\">None found, but the search stopped at the time bound: "
             "incomplete.</p>\n";
    else if (r.single_points.empty())
        o << "<p id=\"spof\">None: no task's non-restorable failure alone blocks the job.</p>\n";
    else {
        o << "<p>A non-restorable failure of one of these alone blocks the job"
          << (page.strict ? " (errors: --strict)" : " (findings; errors with --strict)")
          << ".</p>\n"
          << "<table id=\"spof\"><tr><th>task</th><th>scenario</th><th>why</th></tr>\n";
        for (const auto& p : r.single_points)
            o << "<tr><td>" << h(job.id(p.task)) << "</td><td>" << h(describe(job, p.scenario))
              << "</td><td>" << h(p.why) << "</td></tr>\n";
        o << "</table>\n";
    }
    o << "<h2>Minimal failure sets</h2>\n";
    std::size_t sets = 0;
    bool sets_complete = true;
    for (const auto& fs : r.failure_sets) {
        sets += fs.sets.size();
        sets_complete = sets_complete && fs.complete;
    }
    if (sets == 0)
        o << "<p id=\"failure-sets\">None: no " << r.max_failures
          << " failures of any kind block the job"
          << (sets_complete ? "" : " (the search was incomplete)") << ".</p>\n";
    else {
        o << "<p>Each set of failures together blocks the job, and no smaller part of it does: the "
             "job's minimal "
             "cut sets, failures of any kind included"
          << (page.strict ? " (errors: --strict)" : " (findings; errors with --strict)")
          << (sets_complete ? "" : "; a search was incomplete, so there may be more") << "."
          << " In the job's graph, their tasks have a dashed orange border and the numbers of "
             "their sets.</p>\n"
          << "<table "
             "id=\"failure-sets\"><tr><th>set</th><th>failures</th><th>scenario</th><th>why</th></"
             "tr>\n";
        std::size_t number = 0;
        for (const auto& fs : r.failure_sets)
            for (const auto& set : fs.sets) {
                std::string atoms;
                for (const auto& a : set.atoms)
                    atoms += (atoms.empty() ? "" : ", ") + verify::describe(job, a);
                ++number;
                o << "<tr id=\"failure-set-" << number << "\"><td class=\"num\">" << number
                  << "</td><td>" << h(atoms) << "</td><td>" << h(describe(job, fs.scenario))
                  << "</td><td>" << h(set.blocked) << "</td></tr>\n";
            }
        o << "</table>\n";
    }
    o << "</body>\n</html>\n";
    return o.str();
}

} // namespace hrcplan::cli
