// hrcplan check FILE...: syntax, job rules and static checks, as diagnostics.
#include "cli/commands.hpp"
#include "cli/report.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/verify/checks.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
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
    // Report in file order; diagnostics without a position last.
    auto items = result.diagnostics.items();
    std::stable_sort(items.begin(), items.end(), [](const Diagnostic& a, const Diagnostic& b) {
        auto key = [](const Diagnostic& d) {
            return std::pair{d.pos.known() ? d.pos.line : UINT32_MAX, d.pos.known() ? d.pos.column : UINT32_MAX};
        };
        return key(a) < key(b);
    });
    Diagnostics sorted;
    for (auto& d : items)
        sorted.add(std::move(d));
    result.diagnostics = std::move(sorted);
    return result;
}

LoadedJob load_job(const std::string& file, std::ostream& err) {
    LoadedJob out;
    std::string why;
    auto text = read_file(file, why);
    if (!text) {
        err << "hrcplan: cannot read " << file << ": " << why << "\n";
        out.exit = usage;
        return out;
    }
    out.text = std::move(*text);
    ParseResult parsed = parse_job(out.text);
    if (!parsed.job) {
        err << render(parsed.diagnostics, file, out.text);
        out.exit = failed;
        return out;
    }
    out.job = std::move(parsed.job);
    return out;
}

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
                    plural(job.actor_count(), "actor") + ", " + plural(scenario_space_size(job), "scenario") +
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

    int run(std::ostream& out, std::ostream& err) override {
        nlohmann::json array = nlohmann::json::array();
        int code = ok;
        for (const auto& file : files) {
            std::string why;
            auto text = read_file(file, why);
            if (!text) {
                err << "hrcplan: cannot read " << file << ": " << why << "\n";
                code = usage;
                continue;
            }
            CheckedFile checked = check_text(file, std::move(*text));
            if (werror)
                checked.diagnostics.promote_warnings();
            if (checked.diagnostics.has_errors() && code == ok)
                code = failed;
            if (json) {
                for (const auto& d : checked.diagnostics.items())
                    array.push_back({{"file", file},
                                     {"line", d.pos.line},
                                     {"column", d.pos.column},
                                     {"severity", std::string(to_string(d.severity))},
                                     {"code", d.code},
                                     {"message", d.message}});
            } else {
                out << render(checked.diagnostics, file, checked.text) << summary(checked) << "\n";
            }
        }
        if (json)
            out << array.dump(2) << "\n";
        return code;
    }
};

} // namespace

std::unique_ptr<Command> add_check(CLI::App& app) {
    auto cmd = std::make_unique<Check>();
    cmd->app = app.add_subcommand("check", "Check job files: syntax, rules and every scenario's feasibility");
    cmd->app->add_option("files", cmd->files, "job files")->required();
    cmd->app->add_flag("--json", cmd->json, "write the diagnostics as a JSON array");
    cmd->app->add_flag("--werror", cmd->werror, "treat warnings as errors");
    return cmd;
}

} // namespace hrcplan::cli
