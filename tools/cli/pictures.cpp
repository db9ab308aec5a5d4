// The SVG pictures: Graphviz for the graph, a hand-laid Gantt chart for a run.
#include "cli/pictures.hpp"

#include "cli/scenario_options.hpp"

#include <hrcplan/runtime/json.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <regex>
#include <set>
#include <spawn.h>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace hrcplan::cli {

std::string xml_escape(std::string_view s) {
    std::string out;
    out.reserve(s.size());
    for (char c : s)
        switch (c) {
        case '&':
            out += "&amp;";
            break;
        case '<':
            out += "&lt;";
            break;
        case '>':
            out += "&gt;";
            break;
        case '"':
            out += "&quot;";
            break;
        case '\'':
            out += "&#39;";
            break;
        default:
            out += c;
        }
    return out;
}

static std::string graphviz_failure(std::string log, const std::string& dir) {
    // the temporary directory is gone when the message is read: never named
    for (std::size_t at; (at = log.find(dir)) != std::string::npos;) {
        std::size_t end = at + dir.size();
        while (end < log.size() && log[end] != ':' && log[end] != ' ' && log[end] != '\n')
            ++end;
        log.replace(at, end - at, "the picture");
    }
    if (log.find("longer than 16384") != std::string::npos)
        return "the picture is beyond Graphviz's limits: a string in it (a task's name or "
               "description) is longer than the 16384 characters dot reads";
    if (log.find("Edge length") != std::string::npos ||
        log.find("larger than maximum") != std::string::npos)
        return "the picture is beyond Graphviz's limits: an edge would be longer than the 65535 "
               "points dot lays out (a node too wide, from a long name or description)";
    if (log.size() > 2000)
        log = log.substr(0, 2000) + "...";
    while (!log.empty() && (log.back() == '\n' || log.back() == ' '))
        log.pop_back();
    return "Graphviz's dot failed: " + log;
}

std::optional<std::string> graphviz_svg(const std::string& dot, std::string& why) {
    namespace fs = std::filesystem;
    std::error_code ec;
    // a fresh private directory (mkdtemp): a predictable name could be taken over
    std::string templ = (fs::temp_directory_path(ec) / "hrcplan-dot-XXXXXX").string();
    if (!::mkdtemp(templ.data())) {
        why = std::string("cannot make a temporary directory: ") + std::strerror(errno);
        return std::nullopt;
    }
    fs::path dir = templ;
    fs::path in = dir / "graph.dot", out = dir / "graph.svg", log = dir / "dot.log";
    std::ofstream(in) << dot;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::string a0 = "dot", a1 = "-Tsvg", a2 = in.string(), a3 = "-o", a4 = out.string();
    char* argv[] = {a0.data(), a1.data(), a2.data(), a3.data(), a4.data(), nullptr};
    pid_t pid = 0;
    int rc = posix_spawnp(&pid, "dot", &actions, nullptr, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    std::optional<std::string> svg;
    if (rc != 0) {
        why = std::string("cannot run Graphviz's dot: ") + std::strerror(rc) +
              " (tools/setup.sh installs graphviz)";
    } else {
        int status = 0;
        waitpid(pid, &status, 0);
        std::ifstream f(out);
        std::stringstream s;
        s << f.rdbuf();
        if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && !s.str().empty()) {
            svg = s.str();
        } else {
            std::ifstream l(log);
            std::stringstream m;
            m << l.rdbuf();
            why = graphviz_failure(m.str(), dir.string());
        }
    }
    fs::remove_all(dir, ec);
    return svg;
}

namespace {

// `T4.restore1.ask` -> `T4.restore.ask`: a recovery copy's block task
std::string template_name(const std::string& node) {
    static const std::regex copy(R"(\.(restore|correct)[0-9]+(\.|$))");
    std::string s = node, prev;
    while (s != prev) {
        prev = s;
        s = std::regex_replace(s, copy, ".$1$2", std::regex_constants::format_first_only);
    }
    return s;
}

} // namespace

TraceMarks::TraceMarks(const Job& job) : job_(job) {
    for (TaskId t = 0; t < job.task_count(); ++t)
        known_[job.qualified_id(t)] = t;
}

bool TraceMarks::apply(const std::string& kind, const std::string& node) {
    using O = verify::TaskMark::Outcome;
    std::string name = template_name(node);
    auto t = known_.find(name);
    if (t == known_.end())
        return false;
    auto& m = marks_[name];
    if (kind == "start" || kind == "running") {
        if (m.outcome != O::done)
            m.outcome = O::running;
    } else if (kind == "succeeded") {
        m.outcome = O::done;
    } else if (kind == "failed") {
        m.outcome = O::failed;
        m.failed_once = true;
    } else if (kind == "discarded") {
        if (m.outcome != O::abandoned)
            m.outcome = O::discarded;
    } else if (kind == "abandoned") {
        m.outcome = O::abandoned;
    } else if (kind == "recovery") {
        m.recovery = true;
    }
    if (!job_.is_top_level(t->second))
        m.recovery = true; // a recovery block's task ran: a failure brought it in
    return true;
}

void TraceMarks::ended(const std::string& node) {
    auto m = marks_.find(template_name(node));
    if (m != marks_.end() && m->second.outcome == verify::TaskMark::Outcome::running)
        m->second.outcome = verify::TaskMark::Outcome::done;
}

void TraceMarks::retried(const std::string& node) {
    auto m = marks_.find(template_name(node));
    if (m != marks_.end())
        m->second.failed_once = true;
}

std::optional<std::map<std::string, verify::TaskMark>> marks_from_trace(const Job& job,
                                                                        const std::string& file,
                                                                        const std::string& text,
                                                                        std::ostream& err) {
    TraceMarks marks(job);
    std::istringstream in(text);
    std::string line;
    std::size_t n = 0;
    bool bad = false;
    std::map<std::string, std::string> on_actor; // actor -> the task it was last seen to start
    std::size_t errors = 0;
    constexpr std::size_t max_errors =
        20; // as check: a trace of another job is not 1,000 lines of errors
    auto fail = [&](std::size_t col, const std::string& why) {
        if (++errors <= max_errors)
            err << file << ":" << n << ":" << col << ": error: " << why << "\n";
        bad = true;
    };
    // a trace of another job: its actors are not this job's
    auto known_actor = [&](const std::string& a) { return job.find_actor(a).has_value(); };
    auto apply = [&](const std::string& kind, const std::string& node, std::size_t col) {
        if (!marks.apply(kind, node))
            fail(col, "the job has no task '" + node + "'");
    };
    while (std::getline(in, line)) {
        ++n;
        auto first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos || line[first] == '#')
            continue;
        if (line[first] == '{') {
            auto j = runtime::parse_json(line);
            if (j.is_discarded() || !j.is_object()) {
                fail(first + 1, "not a JSON object");
                continue;
            }
            std::string kind = j.value("event", "");
            if (j.contains("actor") && j["actor"].is_string() &&
                !known_actor(j["actor"].get<std::string>())) {
                fail(first + 1, "the job has no actor '" + j["actor"].get<std::string>() + "'");
                continue;
            }
            if (kind == "scenario" && j.contains("scenario") && j["scenario"].is_object() &&
                j["scenario"].contains("present") && j["scenario"]["present"].is_array()) {
                for (const auto& a : j["scenario"]["present"])
                    if (a.is_string() && !known_actor(a.get<std::string>()))
                        fail(first + 1,
                             "the trace's scenario names actor '" + a.get<std::string>() +
                                 "', which the job does not have: a trace of another job?");
                continue;
            }
            static const std::set<std::string> with_task{
                "start", "running", "succeeded", "failed", "discarded", "recovery", "abandoned"};
            const bool has_task = j.contains("task") && j["task"].is_string();
            const std::string task = has_task ? j["task"].get<std::string>() : "";
            const std::string actor =
                j.contains("actor") && j["actor"].is_string() ? j["actor"].get<std::string>() : "";
            // t's attempt is over, however it ended; by value: t may be a value of on_actor itself
            auto release = [&](const std::string t) {
                for (auto it = on_actor.begin(); it != on_actor.end();)
                    it = it->second == t ? on_actor.erase(it) : std::next(it);
            };
            if ((kind == "start" || kind == "running") && has_task && !actor.empty()) {
                // a run's output: what the actor ran before has ended
                if (auto it = on_actor.find(actor); it != on_actor.end() && it->second != task) {
                    marks.ended(it->second);
                    release(it->second);
                }
                bool again = false;
                for (const auto& [a, t] : on_actor)
                    again = again || t == task;
                if (again || (on_actor.count(actor) && kind == "start"))
                    marks.retried(
                        task); // started again while its attempt seemed to run: that one failed
                release(task);
                on_actor[actor] = task;
            } else if (has_task && kind != "recovery")
                release(task); // succeeded, failed, discarded, abandoned: said outright
            if (kind == "recovery" && j.contains("serves") && j["serves"].is_string()) {
                // a recovery serves a task that failed (a run's output does not say so otherwise)
                std::string served = j["serves"].get<std::string>();
                marks.apply("failed", served);
                release(served);
            }
            if (kind == "finished" && has_task) {
                for (const auto& [a, t] : on_actor)
                    marks.ended(t);
                on_actor.clear();
                apply("succeeded", task, first + 1);
                continue;
            }
            if (with_task.count(kind) && has_task)
                apply(kind, task, first + 1);
            continue; // scenario, choice, summary, accepted...: nothing to colour
        }
        // replay's plain form: START END ACTOR TASK, an attempt that succeeded
        std::istringstream f(line);
        std::string start, end, actor, task;
        if (!(f >> start >> end >> actor >> task)) {
            fail(first + 1, "expected a JSON object or START END ACTOR TASK");
            continue;
        }
        try {
            static_cast<void>(std::stod(start) + std::stod(end)); // only their form matters here
        } catch (const std::exception&) {
            fail(first + 1, "START and END must be numbers");
            continue;
        }
        if (!known_actor(actor)) {
            fail(line.find(actor, first) + 1, "the job has no actor '" + actor + "'");
            continue;
        }
        apply("succeeded", task, line.find(task, first) + 1);
    }
    if (errors > max_errors)
        err << file << ": " << errors - max_errors << " more errors not shown\n";
    if (bad)
        return std::nullopt;
    return marks.marks();
}

namespace {

std::string num(double d) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", d);
    std::string s = buf;
    if (s.size() > 2 && s.substr(s.size() - 2) == ".0")
        s.resize(s.size() - 2);
    return s;
}

double nice_step(double span, int ticks) {
    double raw = span / std::max(ticks, 1);
    double p = std::pow(10.0, std::floor(std::log10(std::max(raw, 1e-9))));
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * p >= raw)
            return m * p;
    return 10 * p;
}

} // namespace

std::string gantt_svg(const Job& job, const std::vector<TraceEvent>& events, double makespan,
                      const std::string& title) {
    // lanes: every actor of the job, in its order
    std::vector<std::string> lanes;
    std::map<std::string, std::size_t> lane_of;
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        lane_of[job.actor(a).name] = lanes.size();
        lanes.push_back(job.actor(a).name);
    }
    struct Bar {
        std::size_t lane;
        double from, to;
        std::string task, description, outcome; // succeeded, failed, interrupted, running
    };
    struct Mark {
        double at;
        std::string kind, text;
    };
    struct Gap {
        std::size_t lane;
        double from, to;
    };
    std::vector<Bar> bars;
    std::vector<Mark> marks;
    std::vector<Gap> gaps;
    std::map<std::string, std::pair<std::size_t, double>> open; // task -> lane, start
    std::map<std::string, std::string> descr;
    std::map<std::size_t, double> away; // lane -> lost at
    double end = makespan;
    for (const auto& e : events) {
        end = std::max(end, e.time);
        auto lane = lane_of.find(e.actor);
        if (e.kind == "start" && lane != lane_of.end()) {
            open[e.task] = {lane->second, e.time};
            descr[e.task] = e.description;
        } else if ((e.kind == "succeeded" || e.kind == "failed") && open.count(e.task)) {
            auto [l, t0] = open[e.task];
            bars.push_back({l, t0, e.time, e.task, descr[e.task], e.kind});
            open.erase(e.task);
            if (e.kind == "failed")
                marks.push_back({e.time, "failure",
                                 e.task + " " +
                                     (e.description.find("non") == 0 ||
                                              e.description.find("non_") != std::string::npos
                                          ? "non-restorable"
                                          : "restorable")});
        } else if (e.kind == "abandoned" && open.count(e.task)) {
            // of no more use: the actor stopped, the time so far is wasted (drawn as interrupted)
            auto [l, t0] = open[e.task];
            bars.push_back({l, t0, e.time, e.task, descr[e.task], "interrupted"});
            open.erase(e.task);
            marks.push_back({e.time, "loss", e.task + " abandoned"});
        } else if (e.kind == "recovery") {
            // "restore path for T4: Ask ..." -> "restore path for T4", once per time
            std::string what = e.description.substr(0, e.description.find(':'));
            bool seen = false;
            for (const auto& m : marks)
                seen = seen || (m.at == e.time && m.kind == "recovery" && m.text == what);
            if (!seen)
                marks.push_back({e.time, "recovery", what});
        } else if (e.kind == "actor_lost" && lane != lane_of.end()) {
            away[lane->second] = e.time;
            for (auto it = open.begin(); it != open.end();)
                if (it->second.first == lane->second) {
                    bars.push_back({it->second.first, it->second.second, e.time, it->first,
                                    descr[it->first], "interrupted"});
                    it = open.erase(it);
                } else {
                    ++it;
                }
            marks.push_back({e.time, "loss", e.actor + " lost"});
        } else if (e.kind == "actor_joined" && lane != lane_of.end()) {
            double from = away.count(lane->second) ? away[lane->second] : 0;
            gaps.push_back({lane->second, from, e.time});
            away.erase(lane->second);
            marks.push_back({e.time, "join", e.actor + " joined"});
        }
    }
    for (const auto& [task, at] : open)
        bars.push_back({at.first, at.second, end, task, descr[task], "running"});
    for (const auto& [lane, from] : away)
        gaps.push_back({lane, from, end});
    if (end <= 0)
        end = 1;

    // the critical path: from the bar that ends last, back through bars that end
    // exactly when the next one starts; a precedence predecessor first, then the
    // same actor's previous bar, then any (a resource freed). It ends at time 0,
    // or at a wait that no bar explains (an actor that joined, say).
    std::vector<bool> critical(bars.size(), false);
    {
        const double eps = 1e-9;
        auto preceded_by = [&](const Bar& b, const Bar& p) {
            auto t = job.find(b.task), q = job.find(p.task);
            bool yes = false;
            if (t && q)
                for_each_ref(job.precedence(*t), [&](TaskId r) { yes = yes || r == *q; });
            return yes;
        };
        std::optional<std::size_t> cur;
        for (std::size_t i = 0; i < bars.size(); ++i)
            if (bars[i].outcome != "running" && (!cur || bars[i].to > bars[*cur].to + eps))
                cur = i;
        std::size_t guard = 0;
        while (cur && !critical[*cur] && guard++ <= bars.size()) {
            critical[*cur] = true;
            const Bar& b = bars[*cur];
            if (b.from <= eps)
                break;
            std::optional<std::size_t> best;
            int best_rank = 3;
            for (std::size_t i = 0; i < bars.size(); ++i) {
                const Bar& p = bars[i];
                if (i == *cur || std::abs(p.to - b.from) > eps || p.outcome == "running")
                    continue;
                int rank = preceded_by(b, p) ? 0 : p.lane == b.lane ? 1 : 2;
                if (rank < best_rank)
                    best = i, best_rank = rank;
            }
            cur = best;
        }
    }
    // the width grows with the makespan, counted in the shortest bar: the
    // shortest bar gets at least 28 px (about four characters), up to 6,000 px
    double shortest = end;
    for (const auto& b : bars)
        if (b.to - b.from > 1e-9)
            shortest = std::min(shortest, b.to - b.from);
    // the lanes' names fit the left margin: "KUKA_LBR_iiwa_14_left_arm (robot)" too
    std::size_t longest = 0;
    for (const auto& l : lanes)
        longest = std::max(longest, l.size() + 8);
    const double left = std::max(90.0, 7.4 * static_cast<double>(longest) + 16), right = 30,
                 lane_h = 40, bar_h = 24;
    const double plot = std::clamp(28.0 * end / std::max(shortest, 1e-9), 840.0, 6000.0);
    const double width = left + plot + right;
    auto x0 = [&](double t) { return left + plot * t / end; };
    // the marks' labels go in rows above the lanes, each row free where a label starts
    std::sort(marks.begin(), marks.end(), [](const Mark& a, const Mark& b) { return a.at < b.at; });
    std::vector<double> row_end;
    std::vector<std::size_t> row_of;
    for (const auto& m : marks) {
        double from = x0(m.at) + 3, len = 6.0 * static_cast<double>(m.text.size() + 2);
        std::size_t r = 0;
        while (r < row_end.size() && row_end[r] > from)
            ++r;
        if (r == row_end.size())
            row_end.push_back(0);
        row_end[r] = from + len;
        row_of.push_back(r);
    }
    const double top = 44 + 12 * static_cast<double>(row_end.size());
    const double axis_y = top + lane_h * static_cast<double>(lanes.size());
    const std::vector<std::pair<std::string, std::string>> legend{
        {"#81c784", "succeeded"},
        {"#e57373", "failed"},
        {"#7fa7e0", "recovery task"},
        {"#f5b041", "interrupted (actor lost, or abandoned)"},
        {"#fff3b0", "running at the end"},
        {"url(#away)", "actor absent"},
        {"#ffffff", "critical path (thick outline)"}};
    const double legend_y = axis_y + 56;
    double legend_rows = 1;
    for (double lx = left; const auto& [fill, text] : legend) {
        const double item = 30 + 6.5 * static_cast<double>(text.size());
        if (lx > left && lx + item > left + plot)
            lx = left, ++legend_rows;
        lx += item;
    }
    const double height = axis_y + 110 + 18 * (legend_rows - 1);
    auto x = [&](double t) { return left + plot * t / end; };
    std::ostringstream o;
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
      << "\" viewBox=\"0 0 " << width << " " << height
      << "\" font-family=\"Helvetica, Arial, sans-serif\">\n"
      << "<title>" << xml_escape(title) << "</title>\n"
      << "<defs><pattern id=\"away\" width=\"8\" height=\"8\" patternUnits=\"userSpaceOnUse\" "
         "patternTransform=\"rotate(45)\"><rect width=\"8\" height=\"8\" fill=\"#f2f2f2\"/>"
         "<line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"8\" stroke=\"#c8c8c8\" "
         "stroke-width=\"3\"/></pattern></defs>\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n"
      << "<text x=\"" << left << "\" y=\"24\" font-size=\"15\" font-weight=\"bold\">"
      << xml_escape(title) << "</text>\n";
    // lanes
    for (std::size_t i = 0; i < lanes.size(); ++i) {
        double y = top + lane_h * static_cast<double>(i);
        o << "<rect class=\"lane\" x=\"" << left << "\" y=\"" << y << "\" width=\"" << plot
          << "\" height=\"" << lane_h << "\" fill=\"" << (i % 2 ? "#fafafa" : "#f3f6fa") << "\"/>\n"
          << "<text class=\"actor\" x=\"" << left - 10 << "\" y=\"" << y + lane_h / 2 + 4
          << "\" font-size=\"13\" text-anchor=\"end\">" << xml_escape(lanes[i]) << " ("
          << (job.actor(static_cast<ActorId>(i)).kind == ActorKind::human ? "human" : "robot")
          << ")</text>\n";
    }
    for (const auto& g : gaps)
        o << "<rect class=\"absent\" x=\"" << x(g.from) << "\" y=\""
          << top + lane_h * static_cast<double>(g.lane) << "\" width=\""
          << std::max(0.0, x(g.to) - x(g.from)) << "\" height=\"" << lane_h
          << "\" fill=\"url(#away)\"><title>" << xml_escape(lanes[g.lane]) << " absent "
          << num(g.from) << "-" << num(g.to) << "</title></rect>\n";
    // axis
    double step = nice_step(end, 10);
    o << "<line x1=\"" << left << "\" y1=\"" << axis_y << "\" x2=\"" << left + plot << "\" y2=\""
      << axis_y << "\" stroke=\"#333\"/>\n";
    for (double t = 0; t <= end + 1e-9; t += step)
        o << "<line x1=\"" << x(t) << "\" y1=\"" << top << "\" x2=\"" << x(t) << "\" y2=\""
          << axis_y + 4 << "\" stroke=\"#e2e2e2\"/>\n<text x=\"" << x(t) << "\" y=\"" << axis_y + 18
          << "\" font-size=\"11\" text-anchor=\"middle\">" << num(t) << "</text>\n";
    o << "<text x=\"" << left + plot << "\" y=\"" << axis_y + 34
      << "\" font-size=\"11\" text-anchor=\"end\">time (the job's duration units)</text>\n";
    // bars
    for (std::size_t bi = 0; bi < bars.size(); ++bi) {
        const Bar& b = bars[bi];
        const bool on_path = critical[bi];
        bool recovery = b.task.find(".restore") != std::string::npos ||
                        b.task.find(".correct") != std::string::npos;
        std::string fill = b.outcome == "failed"        ? "#e57373"
                           : b.outcome == "interrupted" ? "#f5b041"
                           : b.outcome == "running"     ? "#fff3b0"
                           : recovery                   ? "#7fa7e0"
                                                        : "#81c784";
        double y = top + lane_h * static_cast<double>(b.lane) + (lane_h - bar_h) / 2;
        double w = std::max(1.0, x(b.to) - x(b.from));
        // a recovery bar says which task it recovers: T4 for T4.restore1.home
        const std::string recovers = recovery ? b.task.substr(0, b.task.find('.')) : "";
        o << "<g class=\"bar " << b.outcome << (recovery ? " recovery" : "") << "\" data-task=\""
          << xml_escape(b.task) << (recovery ? "\" data-recovers=\"" + xml_escape(recovers) : "")
          << (on_path ? "\" data-path=\"critical" : "") << "\"><title>" << xml_escape(b.task)
          << " (" << xml_escape(b.description) << "): " << num(b.from) << "-" << num(b.to) << ", "
          << b.outcome << (on_path ? ", on the critical path" : "")
          << (recovery ? ", recovering " + xml_escape(recovers) : "") << "</title>\n"
          << "<rect x=\"" << x(b.from) << "\" y=\"" << y << "\" width=\"" << w << "\" height=\""
          << bar_h << "\" rx=\"3\" fill=\"" << fill << "\" stroke=\"" << (on_path ? "#000" : "#333")
          << "\" stroke-width=\"" << (on_path ? "2.6" : "0.8") << "\"/>\n";
        // the task's name if it fits, else its last part (`home` of T4.restore1.home)
        std::string label = b.task;
        if (w < 6.5 * static_cast<double>(label.size()) && recovery)
            label = recovers + ": " + label.substr(label.rfind('.') + 1); // T4: home
        if (w < 6.5 * static_cast<double>(label.size()))
            label = label.substr(label.rfind('.') + 1);
        if (w < 6.5 * static_cast<double>(label.size()) && recovery)
            label = recovers; // at least the task it recovers (the tooltip has the rest)
        if (w >= 6.5 * static_cast<double>(label.size()))
            o << "<text x=\"" << x(b.from) + w / 2 << "\" y=\"" << y + bar_h / 2 + 4
              << "\" font-size=\"11\" text-anchor=\"middle\">" << xml_escape(label) << "</text>\n";
        if (b.outcome == "failed")
            o << "<path d=\"M" << x(b.to) - 6 << " " << y + 4 << " l12 " << bar_h - 8 << " M"
              << x(b.to) + 6 << " " << y + 4 << " l-12 " << bar_h - 8
              << "\" stroke=\"#b71c1c\" stroke-width=\"2.5\"/>\n";
        o << "</g>\n";
    }
    // failures, recoveries, losses on the axis
    for (std::size_t i = 0; i < marks.size(); ++i) {
        const Mark& m = marks[i];
        std::string colour = m.kind == "failure"    ? "#c62828"
                             : m.kind == "recovery" ? "#1f5fbf"
                                                    : "#666666";
        double k = static_cast<double>(row_end.size() - 1 - row_of[i]);
        o << "<g class=\"mark " << m.kind << "\"><title>" << num(m.at) << ": " << xml_escape(m.text)
          << "</title>"
          << "<line x1=\"" << x(m.at) << "\" y1=\"" << top - 6 << "\" x2=\"" << x(m.at)
          << "\" y2=\"" << axis_y << "\" stroke=\"" << colour
          << "\" stroke-dasharray=\"4 3\" stroke-width=\"1.2\"/>"
          << "<text x=\"" << x(m.at) + 3 << "\" y=\"" << top - 8 - 12 * k
          << "\" font-size=\"10\" fill=\"" << colour << "\">"
          << (m.kind == "failure"    ? "✗ "
              : m.kind == "recovery" ? "↻ "
                                     : "")
          << xml_escape(m.text) << "</text></g>\n";
    }
    // legend, in rows that fit the width (laid out with the height, above)
    double ly = legend_y, lx = left;
    for (const auto& [fill, text] : legend) {
        const double item = 30 + 6.5 * static_cast<double>(text.size());
        if (lx > left && lx + item > left + plot)
            lx = left, ly += 18;
        const bool path_key = text.rfind("critical", 0) == 0;
        o << "<rect" << (path_key ? " class=\"legend-critical\"" : "") << " x=\"" << lx << "\" y=\""
          << ly << "\" width=\"16\" height=\"12\" fill=\"" << fill << "\" stroke=\""
          << (path_key ? "#000" : "#333") << "\" stroke-width=\"" << (path_key ? "2.6" : "0.6")
          << "\"/><text x=\"" << lx + 22 << "\" y=\"" << ly + 10 << "\" font-size=\"11\">" << text
          << "</text>\n";
        lx += item;
    }
    o << "<text x=\"" << left << "\" y=\"" << ly + 32
      << "\" font-size=\"11\" fill=\"#555\">makespan " << num(makespan)
      << "; dashed lines: failures (red), recoveries (blue), losses and joins (grey)</text>\n";
    o << "</svg>\n";
    return o.str();
}

} // namespace hrcplan::cli
