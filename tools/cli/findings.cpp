#include "cli/findings.hpp"

#include <cctype>

namespace hrcplan::cli {

std::optional<TaskId> job_task(const Job& job, std::string_view name) {
    auto t = job.find(name.substr(0, name.find('.')));
    if (t && job.block_of(*t) == no_block)
        return t;
    return std::nullopt;
}

TaskId counterexample_task(const Job& job, const verify::Counterexample& c) {
    for (auto it = c.events.rbegin(); it != c.events.rend(); ++it)
        if (const auto* f = std::get_if<Failed>(&*it))
            if (auto t = job_task(job, f->task))
                return *t;
    // the first word of the message that names a task of the job
    const std::string& m = c.message;
    for (std::size_t i = 0; i < m.size();) {
        auto word = [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '.'; };
        if (!word(m[i])) {
            ++i;
            continue;
        }
        std::size_t j = i;
        while (j < m.size() && word(m[j]))
            ++j;
        std::string_view w(m.data() + i, j - i);
        while (!w.empty() && w.back() == '.')
            w.remove_suffix(1);
        if (auto t = job_task(job, w))
            return *t;
        i = j;
    }
    return job.final_task();
}

nlohmann::json diagnostics_json(const Diagnostics& ds, const std::string& file) {
    nlohmann::json array = nlohmann::json::array();
    for (const auto& d : ds.items())
        array.push_back({{"file", file},
                         {"line", d.pos.line},
                         {"column", d.pos.column},
                         {"severity", std::string(to_string(d.severity))},
                         {"code", d.code},
                         {"message", d.message}});
    return array;
}

void VerifyFindings::counterexample(const std::string& engine, const Scenario& s, const verify::Counterexample& c) {
    diagnostics.error("counterexample",
                      std::string(verify::to_string(c.property)) + " (" + verify::describe(c.property) + ") fails in scenario " +
                          describe(*job, s) + " (" + engine + "): " + c.message,
                      job->pos(counterexample_task(*job, c)));
}

void VerifyFindings::single_point(const verify::SinglePoint& p) {
    std::string message = std::string(job->id(p.task)) + " is a single point of failure in scenario " +
                          describe(*job, p.scenario) + ": " + p.why;
    if (strict)
        diagnostics.error("single-point-of-failure", message, job->pos(p.task));
    else
        diagnostics.warning("single-point-of-failure", message, job->pos(p.task));
}

void VerifyFindings::failure_set(const Scenario& s, const verify::FailureSet& set) {
    std::string text;
    SourcePos pos;
    for (const auto& a : set.atoms) {
        text += (text.empty() ? "" : ", ") + verify::describe(*job, a);
        if (!pos.known() && a.task != no_task)
            pos = job->pos(a.task);
    }
    std::string message = "failure set {" + text + "} blocks the job in scenario " + describe(*job, s) + ": " + set.blocked;
    if (strict)
        diagnostics.error("failure-set", message, pos);
    else
        diagnostics.warning("failure-set", message, pos);
}

} // namespace hrcplan::cli
