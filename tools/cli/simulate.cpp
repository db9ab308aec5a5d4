// hrcplan simulate FILE: a deterministic run with durations and a scripted monitor.
#include "cli/commands.hpp"
#include "cli/output_file.hpp"
#include "cli/pictures.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/simulate.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <ostream>

namespace hrcplan::cli {

namespace {

std::string pad(std::string s, std::size_t width) {
    if (s.size() < width)
        s += std::string(width - s.size(), ' ');
    return s;
}

std::string percent(double f) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f%%", f * 100);
    return buf;
}

struct Simulate : Command {
    std::string file;
    ScenarioOptions scenario;
    std::vector<std::string> fail, lose, join;
    bool json = false;
    std::string gantt;
    int max_failures = StartOptions{}.max_failures;

    std::optional<std::string> script(const Job& job, SimulationScript& out) const {
        for (const auto& f : fail) {
            auto eq = f.find('=');
            if (eq == std::string::npos || eq == 0)
                return "--fail " + f + ": expected TASK=KIND[,KIND...]";
            std::vector<FailureKind> kinds;
            std::string rest = f.substr(eq + 1);
            for (std::size_t at = 0; at <= rest.size();) {
                std::size_t comma = rest.find(',', at);
                std::string kind =
                    rest.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
                if (kind == "restorable")
                    kinds.push_back(FailureKind::restorable);
                else if (kind == "non_restorable" || kind == "non-restorable")
                    kinds.push_back(FailureKind::non_restorable);
                else
                    return "--fail " + f + ": '" + kind +
                           "' is neither restorable nor non_restorable";
                if (comma == std::string::npos)
                    break;
                at = comma + 1;
            }
            std::string task = f.substr(0, eq);
            // a job task, or a recovery copy of one (`T4.restore1.ask`), which
            // exists only once that recovery happens
            if (!job.find(task.substr(0, task.find('.'))))
                return "--fail " + f + ": the job has no task '" + task.substr(0, task.find('.')) +
                       "'";
            if (!names_task_or_copy(job, task))
                return "--fail " + f + ": '" + task +
                       "' is neither a task of the job nor a recovery copy of one";
            // a task named again goes on where the last --fail of it ended:
            // `--fail A=restorable --fail A=non_restorable` is A=restorable,non_restorable
            auto& script = out.failures[task];
            script.insert(script.end(), kinds.begin(), kinds.end());
        }
        auto at_time =
            [&](const std::string& opt, const std::string& v,
                std::vector<std::pair<std::string, double>>& into) -> std::optional<std::string> {
            auto at = v.find('@');
            if (at == std::string::npos)
                return opt + " " + v + ": expected ACTOR@TIME";
            std::string actor = v.substr(0, at);
            if (!job.find_actor(actor))
                return opt + " " + v + ": no actor '" + actor + "'";
            try {
                // decimal only (std::stod also takes 0x10, inf and nan)
                const std::string text = v.substr(at + 1);
                if (text.empty() || text.find_first_not_of("0123456789.") != std::string::npos)
                    throw std::invalid_argument("time");
                std::size_t used = 0;
                double t = std::stod(v.substr(at + 1), &used);
                if (used != v.size() - at - 1 || !(t >= 0) || !std::isfinite(t))
                    throw std::invalid_argument("time");
                into.emplace_back(actor, t);
            } catch (const std::exception&) {
                return opt + " " + v +
                       ": the time must be a decimal number >= 0 (seconds, as 12 or 2.5)";
            }
            return std::nullopt;
        };
        for (const auto& l : lose)
            if (auto e = at_time("--lose", l, out.losses))
                return e;
        for (const auto& j : join)
            if (auto e = at_time("--join", j, out.joins))
                return e;
        return std::nullopt;
    }

    int run(std::ostream& out, std::ostream& err) override {
        JobAndScenario loaded = load_job_and_scenario(file, scenario, err, json ? &out : nullptr);
        if (!loaded.job)
            return loaded.exit;
        const Job& job = *loaded.job;
        const Scenario& sc = loaded.scenario;
        SimulationScript script_;
        if (auto e = script(job, script_)) {
            err << "hrcplan: " << *e << "\n";
            return usage;
        }
        auto sim = simulate(job, sc, script_, StartOptions{max_failures});
        if (!sim.ok()) {
            err << "hrcplan: " << sim.error().message << "\n";
            return usage;
        }
        const Simulation& s = sim.value();
        if (!gantt.empty()) {
            if (auto why = wrong_extension("--gantt", gantt, {"svg"})) {
                err << "hrcplan: " << *why << "\n";
                return usage;
            }
            const std::string why_not = write_output(
                gantt, gantt_svg(job, s.events, s.summary.makespan,
                                 std::string(job.name()) + ", " + describe(job, sc) + ": " +
                                     (s.summary.finished ? "finished" : "blocked") + " at " +
                                     format_number(s.summary.makespan)));
            if (!why_not.empty()) {
                err << "hrcplan: " << why_not << "\n";
                return usage;
            }
        }
        if (json)
            write_json(job, sc, s, out);
        else
            write_text(job, sc, s, out);
        return s.summary.finished ? ok : failed;
    }

    static void write_json(const Job& job, const Scenario& sc, const Simulation& s,
                           std::ostream& out) {
        // first the scenario, so that `hrcplan replay` checks the run in it
        nlohmann::json present = nlohmann::json::array(), levels = nlohmann::json::object();
        for (ActorId a = 0; a < job.actor_count(); ++a) {
            if (!sc.present[a])
                continue;
            present.push_back(job.actor(a).name);
            if (job.actor(a).kind == ActorKind::human)
                levels[job.actor(a).name] = sc.level[a];
        }
        out << nlohmann::json{{"event", "scenario"},
                              {"time", 0.0},
                              {"present", present},
                              {"levels", levels},
                              {"description", describe(job, sc)}}
                   .dump()
            << "\n";
        for (const auto& e : s.events) {
            nlohmann::json j{{"event", e.kind}, {"time", e.time}};
            if (!e.task.empty())
                j["task"] = e.task;
            if (!e.actor.empty())
                j["actor"] = e.actor;
            if (!e.description.empty())
                j["description"] = e.description;
            out << j.dump() << "\n" << std::flush;
        }
        const SimulationSummary& m = s.summary;
        nlohmann::json actors = nlohmann::json::array();
        for (const auto& a : m.actors)
            actors.push_back({{"actor", a.name},
                              {"kind", std::string(to_string(a.kind))},
                              {"tasks", a.tasks},
                              {"busy", a.busy},
                              {"idle", a.idle},
                              {"present", a.present},
                              {"wasted", a.wasted},
                              {"functional_delay", a.functional_delay}});
        nlohmann::json summary{{"event", "summary"},
                               {"finished", m.finished},
                               {"makespan", m.makespan},
                               {"wasted", m.wasted},
                               {"actors", actors},
                               {"fluency",
                                {{"human_idle", m.fluency.human_idle},
                                 {"robot_idle", m.fluency.robot_idle},
                                 {"concurrent_activity", m.fluency.concurrent_activity},
                                 {"functional_delay", m.fluency.functional_delay}}}};
        if (!m.finished)
            summary["blocked"] = m.blocked;
        out << summary.dump() << "\n";
    }

    static void write_text(const Job& job, const Scenario& sc, const Simulation& s,
                           std::ostream& out) {
        out << job.name() << ", scenario " << describe(job, sc) << "\n\n";
        std::size_t actor_width = 6, task_width = 6;
        for (const auto& e : s.events) {
            actor_width = std::max(actor_width, e.actor.size() + 2);
            task_width = std::max(task_width, e.task.size() + 2);
        }
        out << "  time  " << pad("actor", actor_width) << pad("event", 13)
            << pad("task", task_width) << "description\n";
        for (const auto& e : s.events) {
            std::string t = format_number(e.time);
            std::string line = std::string(t.size() < 6 ? 6 - t.size() : 0, ' ') + t + "  " +
                               pad(e.actor, actor_width) + pad(e.kind, 13) +
                               pad(e.task, task_width) + e.description;
            while (!line.empty() && line.back() == ' ')
                line.pop_back();
            out << line << "\n";
        }
        const SimulationSummary& m = s.summary;
        out << "\n";
        if (m.finished)
            out << "finished: makespan " << format_number(m.makespan) << "\n";
        else
            out << "blocked at " << format_number(m.makespan) << ": " << m.blocked << "\n";
        for (const auto& a : m.actors)
            if (!a.ever_present)
                out << "  " << pad(a.name + ":", 6) << "absent\n";
            else
                out << "  " << pad(a.name + ":", 6) << a.tasks << " tasks, busy "
                    << format_number(a.busy) << ", idle " << format_number(a.idle) << ", wasted "
                    << format_number(a.wasted) << "\n";
        out << "wasted work: " << format_number(m.wasted) << "\n";
        out << "fluency: human idle " << percent(m.fluency.human_idle) << ", robot idle "
            << percent(m.fluency.robot_idle) << ", concurrent activity "
            << percent(m.fluency.concurrent_activity) << ", functional delay "
            << percent(m.fluency.functional_delay) << "\n";
    }
};

} // namespace

std::unique_ptr<Command> add_simulate(CLI::App& app) {
    auto cmd = std::make_unique<Simulate>();
    cmd->app =
        app.add_subcommand("simulate", "Run a job with its durations and a scripted monitor");
    cmd->app->add_option("file", cmd->file, "job file (- reads standard input)")->required();
    cmd->scenario.add_to(*cmd->app);
    cmd->app->add_option("--fail", cmd->fail,
                         "TASK=KIND[,KIND...]: the n-th attempt gets the n-th outcome "
                         "(restorable, non_restorable); other attempts succeed; a task "
                         "named again appends to its outcomes");
    cmd->app->add_option("--lose", cmd->lose,
                         "ACTOR@TIME: the actor is lost at that time (repeatable)");
    cmd->app->add_option("--join", cmd->join,
                         "ACTOR@TIME: the actor joins at that time (repeatable)");
    cmd->app
        ->add_option("--max-failures", cmd->max_failures,
                     "the failure bound of the run (default 16)")
        ->check(whole_in(0, INT_MAX));
    cmd->app->add_flag("--json", cmd->json, "one JSON object per event, then a summary line");
    cmd->app
        ->add_option("--gantt", cmd->gantt,
                     "also draw the run as a Gantt chart to PATH.svg (SVG only), a lane per actor")
        ->check(non_empty_path());
    return cmd;
}

} // namespace hrcplan::cli
