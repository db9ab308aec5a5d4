// hrcplan check FILE...: syntax, job rules and static checks, as diagnostics.
#include "cli/commands.hpp"
#include "cli/findings.hpp"
#include "cli/output_file.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/verify/checks.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <ostream>

namespace hrcplan::cli {

CheckedFile check_text(const std::string& file, std::string text) {
    CheckedFile result;
    result.file = file;
    result.text = std::move(text);
    ParseResult parsed = parse_job(result.text);
    result.diagnostics = std::move(parsed.diagnostics);
    if (parsed.job) {
        result.diagnostics.append(verify::check_job(*parsed.job));
        result.job = std::move(parsed.job);
    }
    result.diagnostics = in_file_order(std::move(result.diagnostics));
    return result;
}

Diagnostics in_file_order(Diagnostics diagnostics) {
    // diagnostics without a position last; equal positions as they came
    auto items = diagnostics.items();
    std::stable_sort(items.begin(), items.end(), [](const Diagnostic& a, const Diagnostic& b) {
        auto key = [](const Diagnostic& d) {
            return std::pair{d.pos.known() ? d.pos.line : UINT32_MAX,
                             d.pos.known() ? d.pos.column : UINT32_MAX};
        };
        return key(a) < key(b);
    });
    Diagnostics sorted;
    for (auto& d : items)
        sorted.add(std::move(d));
    return sorted;
}

LoadedJob load_job(const std::string& file, std::ostream& err, std::ostream* json) {
    LoadedJob out;
    std::string why;
    auto text = read_file(file, why);
    if (!text) {
        err << "hrcplan: cannot read " << display_name(file) << ": " << why << "\n";
        out.exit = usage;
        return out;
    }
    out.text = std::move(*text);
    ParseResult parsed = parse_job(out.text);
    parsed.diagnostics = in_file_order(std::move(parsed.diagnostics));
    if (!parsed.job) {
        err << render(parsed.diagnostics, display_name(file), out.text);
        if (json)
            *json << nlohmann::json{{"file", display_name(file)},
                                    {"diagnostics",
                                     diagnostics_json(parsed.diagnostics, display_name(file))},
                                    {"verdict", "failed"}}
                         .dump()
                  << "\n";
        out.exit = failed;
        return out;
    }
    out.job = std::move(parsed.job);
    return out;
}

namespace {
// The number of scenarios exactly, in decimal, however large (scenario_space_size
// stops at 2^64 - 1): "12 scenarios", or "more than 2^64 scenarios (a number of
// 302 digits)" past 20 digits.
std::string scenario_count(const Job& job) {
    std::vector<std::uint32_t> limbs{1}; // base 10^9, least significant first
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        const Actor& actor = job.actor(a);
        std::uint64_t choices =
            actor.kind == ActorKind::human
                ? static_cast<std::uint64_t>(actor.max_level - actor.min_level + 1)
                : 1;
        if (actor.optional)
            ++choices;
        std::uint64_t carry = 0;
        for (auto& limb : limbs) {
            std::uint64_t v = limb * choices + carry;
            limb = static_cast<std::uint32_t>(v % 1000000000u);
            carry = v / 1000000000u;
        }
        while (carry) {
            limbs.push_back(static_cast<std::uint32_t>(carry % 1000000000u));
            carry /= 1000000000u;
        }
    }
    std::string digits = std::to_string(limbs.back());
    for (std::size_t i = limbs.size() - 1; i-- > 0;) {
        std::string part = std::to_string(limbs[i]);
        digits += std::string(9 - part.size(), '0') + part;
    }
    if (digits.size() > 20) // at least 10^20, more than 2^64
        return "more than 2^64 scenarios (a number of " + std::to_string(digits.size()) +
               " digits)";
    return digits + (digits == "1" ? " scenario" : " scenarios");
}
} // namespace

std::string summary(const CheckedFile& f) {
    auto errors = f.diagnostics.error_count();
    auto warnings = f.diagnostics.warning_count();
    auto plural = [](std::size_t n, const char* word) {
        return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
    };
    if (errors || !f.job)
        return f.file + ": " + plural(errors, "error") + ", " + plural(warnings, "warning");
    const Job& job = *f.job;
    std::string s = f.file + ": ok: " + plural(job.top_level_count(), "task") + ", " +
                    plural(job.actor_count(), "actor") + ", " + scenario_count(job) +
                    ", every scenario feasible";
    if (warnings)
        s += "; " + plural(warnings, "warning");
    return s;
}

namespace {

struct Check : Command {
    std::vector<std::string> files;
    bool json = false;
    bool werror = false;
    bool scenarios = false;
    std::string smt2_dir;

    // every scenario, as Z3 and the fixpoint judge it, with Z3's witness schedule
    // false when a query file cannot be written
    bool write_scenarios(const CheckedFile& f, std::ostream& out, std::ostream& err) const {
        const Job& job = *f.job;
        auto verdicts = verify::scenario_verdicts(job, !smt2_dir.empty());
        if (verdicts.empty()) {
            out << "  (more than " << verify::z3_scenario_limit << " scenarios: not listed)\n";
            return true;
        }
        std::string stem =
            f.file == "<stdin>" ? "stdin" : std::filesystem::path(f.file).stem().string();
        auto query_path = [&](std::size_t i) {
            return (std::filesystem::path(smt2_dir) /
                    (stem + ".scenario" + std::to_string(i + 1) + ".smt2"))
                .string();
        };
        // every query file is written, or none is: one that is read-only, a FIFO
        // nobody reads, or a full disk does not leave the directory half old, half
        // new (write_outputs writes every temporary file before it renames any)
        std::vector<std::pair<std::string, std::string>> queries;
        for (std::size_t i = 0; i < verdicts.size(); ++i) {
            const auto& v = verdicts[i];
            out << "  scenario " << describe(job, v.scenario) << ": ";
            if (v.timed_out)
                out << "Z3 ran out of time; the fixpoint says "
                    << (v.fixpoint ? "feasible" : "infeasible");
            else if (v.z3 != v.fixpoint)
                out << "Z3 and the fixpoint DISAGREE";
            else if (!v.z3)
                out << "infeasible (Z3 and the fixpoint agree)";
            else {
                out << "feasible (Z3 and the fixpoint agree); witness, makespan "
                    << format_number(v.makespan) << ":";
                for (std::size_t k = 0; k < v.witness.size(); ++k)
                    out << (k ? "," : "") << " " << job.id(v.witness[k].first) << " "
                        << job.actor(v.witness[k].second).name << "@" << format_number(v.start[k]);
            }
            out << "\n";
            if (!smt2_dir.empty())
                queries.emplace_back(query_path(i), "; " + f.file + ", scenario " +
                                                        describe(job, v.scenario) + "\n" + v.smt2);
        }
        if (queries.empty())
            return true;
        auto why = write_outputs(queries);
        for (const auto& w : why)
            err << "hrcplan: " << w << "\n";
        if (!why.empty())
            err << "hrcplan: check --smt2: no query file written\n";
        return why.empty();
    }

    int run(std::ostream& out, std::ostream& err) override {
        nlohmann::json array = nlohmann::json::array();
        int code = ok;
        for (const auto& file : files) {
            std::string why;
            auto text = read_file(file, why);
            if (!text) {
                err << "hrcplan: cannot read " << display_name(file) << ": " << why << "\n";
                code = usage;
                continue;
            }
            CheckedFile checked = check_text(display_name(file), std::move(*text));
            if (werror)
                checked.diagnostics.promote_warnings();
            if (checked.diagnostics.has_errors() && code == ok)
                code = failed;
            if (json) {
                for (const auto& d : checked.diagnostics.items())
                    array.push_back({{"file", display_name(file)},
                                     {"line", d.pos.line},
                                     {"column", d.pos.column},
                                     {"severity", std::string(to_string(d.severity))},
                                     {"code", d.code},
                                     {"message", d.message}});
            } else {
                // the diagnostics on standard error (GNU format), the summary on standard output
                err << render(checked.diagnostics, display_name(file), checked.text);
                out << summary(checked) << "\n";
                if ((scenarios || !smt2_dir.empty()) && checked.job &&
                    !write_scenarios(checked, out, err))
                    code = usage;
            }
        }
        // an unreadable input is no result: nothing on standard output, exit 2
        if (json && code != usage)
            out << array.dump(2) << "\n";
        return code;
    }
};

} // namespace

std::unique_ptr<Command> add_check(CLI::App& app) {
    auto cmd = std::make_unique<Check>();
    cmd->app = app.add_subcommand(
        "check", "Check job files: syntax, rules and every scenario's feasibility");
    cmd->app->add_option("files", cmd->files, "job files (- reads standard input)")->required();
    cmd->app->add_flag("--json", cmd->json, "write the diagnostics as a JSON array");
    cmd->app->add_flag("--werror", cmd->werror, "treat warnings as errors");
    cmd->app->add_flag("--scenarios", cmd->scenarios,
                       "list every scenario with its verdict by Z3 and by the fixpoint, and Z3's "
                       "witness schedule");
    cmd->app
        ->add_option(
            "--smt2", cmd->smt2_dir,
            "write each scenario's Z3 query to DIR/<job>.scenarioN.smt2 (in --scenarios order)")
        ->check(CLI::ExistingDirectory);
    return cmd;
}

} // namespace hrcplan::cli
