// hrcplan schedule FILE: a feasible (or, with --optimal, a minimum-makespan)
// nominal schedule from Z3, beside the online scheduler's simulated makespan.
#include "cli/commands.hpp"
#include "cli/output_file.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"

#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>

#include <fstream>
#include <ostream>

namespace hrcplan::cli {

namespace {

struct ScheduleCommand : Command {
    std::string file;
    ScenarioOptions scenario;
    bool optimal = false;
    bool json = false;
    std::string smt2_path;
    unsigned timeout_ms = 60000;

    int run(std::ostream& out, std::ostream& err) override {
        JobAndScenario loaded = load_job_and_scenario(file, scenario, err, json ? &out : nullptr);
        if (!loaded.job)
            return loaded.exit;
        const Job& job = *loaded.job;
        const Scenario& sc = loaded.scenario;
        // --timeout bounds the whole command: the online run first, then Z3 with
        // what is left
        const auto began = std::chrono::steady_clock::now();
        auto online = simulate(job, sc, {});
        std::optional<double> online_makespan;
        if (online.ok() && online.value().summary.finished)
            online_makespan = online.value().summary.makespan;
        verify::ScheduleOptions options;
        options.optimal = optimal;
        options.upper_bound = optimal ? online_makespan : std::nullopt;
        options.timeout_ms = timeout_ms;
        if (timeout_ms) {
            const auto spent = std::chrono::duration_cast<std::chrono::milliseconds>(
                                   std::chrono::steady_clock::now() - began)
                                   .count();
            options.timeout_ms = static_cast<unsigned>(
                std::max<long long>(1, static_cast<long long>(timeout_ms) - spent));
        }
        options.smt2 = !smt2_path.empty();
        verify::ScheduleResult r = verify::z3_schedule(job, sc, options);
        if (!smt2_path.empty()) {
            const std::string why_not = write_output(smt2_path, r.smt2);
            if (!why_not.empty()) {
                err << "hrcplan: " << why_not << "\n";
                return usage;
            }
        }
        if (json) {
            nlohmann::json rows = nlohmann::json::array();
            for (const auto& t : r.schedule)
                rows.push_back({{"start", t.start},
                                {"end", t.end},
                                {"actor", job.actor(t.actor).name},
                                {"task", std::string(job.id(t.task))}});
            nlohmann::json j{{"scenario", describe(job, sc)},
                             {"feasible", r.feasible},
                             {"optimal", r.proven_optimal},
                             {"timed_out", r.timed_out},
                             {"makespan", r.makespan},
                             {"schedule", rows},
                             {"why", r.why}};
            // null when the online scheduler does not finish in the scenario
            j["online_makespan"] =
                online_makespan ? nlohmann::json(*online_makespan) : nlohmann::json();
            out << j.dump(2) << "\n";
        } else {
            out << job.name() << ", scenario " << describe(job, sc) << "\n";
            if (r.timed_out) {
                out << "no answer: Z3 ran out of time (" << timeout_ms << " ms)\n";
            } else if (!r.feasible) {
                out << "no schedule: ";
                for (std::size_t i = 0; i < r.why.size(); ++i)
                    out << (i ? "; " : "") << r.why[i];
                out << "\n";
            } else {
                // columns as wide as their longest entry (times of 1e9 s have 10 digits)
                std::size_t ws = 8, we = 9, wa = 5;
                for (const auto& t : r.schedule) {
                    ws = std::max(ws, format_number(t.start).size() + 2);
                    we = std::max(we, format_number(t.end).size() + 2);
                    wa = std::max(wa, job.actor(t.actor).name.size());
                }
                auto right = [](const std::string& v, std::size_t w) {
                    return std::string(w - std::min(w, v.size()), ' ') + v;
                };
                auto left = [](const std::string& v, std::size_t w) {
                    return v + std::string(w - std::min(w, v.size()), ' ');
                };
                out << "\n"
                    << right("start", ws) << right("end", we) << "  " << left("actor", wa)
                    << "  task\n";
                for (const auto& t : r.schedule)
                    out << right(format_number(t.start), ws) << right(format_number(t.end), we)
                        << "  " << left(job.actor(t.actor).name, wa) << "  " << job.id(t.task)
                        << "  " << job.description(t.task) << "\n";
                out << "\nmakespan " << format_number(r.makespan)
                    << (optimal ? " (minimum, proven by Z3)"
                                : " (a feasible schedule; --optimal for the minimum)");
                if (online_makespan)
                    out << "; the online scheduler: " << format_number(*online_makespan);
                out << "\n";
            }
        }
        if (r.timed_out)
            return failed;
        return r.feasible ? ok : failed;
    }
};

} // namespace

std::unique_ptr<Command> add_schedule(CLI::App& app) {
    auto cmd = std::make_unique<ScheduleCommand>();
    cmd->app = app.add_subcommand(
        "schedule", "A nominal schedule from Z3 (with --optimal, the minimum makespan)");
    cmd->app->add_option("file", cmd->file, "job file (- reads standard input)")->required();
    cmd->scenario.add_to(*cmd->app);
    cmd->app->add_flag("--optimal", cmd->optimal, "minimise the makespan");
    cmd->app->add_flag("--json", cmd->json, "write the result as JSON");
    cmd->app->add_option("--smt2", cmd->smt2_path, "write the SMT-LIB text of the query to PATH")
        ->check(non_empty_path());
    cmd->app
        ->add_option("--timeout", cmd->timeout_ms,
                     "Z3's time limit in milliseconds (default 60000; 0: none)")
        ->check(whole_in(0, 86400000));
    return cmd;
}

} // namespace hrcplan::cli
