#include "cli/verify_text.hpp"

#include "cli/driver.hpp"
#include "cli/findings.hpp"

#include <algorithm>
#include <iomanip>
#include <map>
#include <ostream>
#include <sstream>

namespace hrcplan::cli {

namespace {

std::string seconds(double s) {
    std::ostringstream o;
    o << std::fixed << std::setprecision(s < 10 ? 2 : 1) << s << " s";
    return o.str();
}

std::string scientific(double p) {
    std::ostringstream o;
    o << std::setprecision(2) << p;
    return o.str();
}

std::string verdict_cell(bool complete, bool holds,
                         const std::optional<verify::Counterexample>& c) {
    return !complete ? "INCOMPLETE"
           : holds   ? "all hold"
                     : std::string("FAILS ") + (c ? verify::to_string(c->property) : "?");
}

nlohmann::json events_json(const std::vector<Event>& events) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& ev : events)
        out.push_back(to_json(ev));
    return out;
}

// A counterexample's events, replayed in the core, as the text report's timeline.
void print_replay(std::ostream& out, const Job& job, const verify::Counterexample& c, int k) {
    out << "step  event" << std::string(30, ' ') << "then started\n";
    auto rep = verify::replay_events(job, c.scenario, c.events, k);
    for (const auto& l : rep.lines)
        out << "   " << l << "\n";
    if (rep.finished)
        out << "   the final task is done\n";
    else if (rep.blocked)
        out << "   blocked: " << *rep.blocked << "\n";
    out << "\n";
}

void print_failure_sets(std::ostream& out, const Job& job, const verify::VerifyReport& r,
                        bool strict) {
    std::size_t count = 0;
    for (const auto& f : r.failure_sets)
        count += f.sets.size();
    if (count == 0) {
        out << "minimal failure sets (up to " << r.max_failures << "): none"
            << (r.failure_sets_complete ? "" : " found (the search was incomplete)") << "\n";
        return;
    }
    out << "minimal failure sets (up to " << r.max_failures
        << " failures of any kind that block the job"
        << (strict ? "; errors with --strict" : "; findings, errors with --strict") << "):\n";
    // each set once, with the scenarios where it blocks (smallest sets first)
    // (sets with the same reason: the reason names the scenario's absent actors)
    using Key = std::pair<std::vector<verify::FailureAtom>, std::string>;
    std::vector<std::pair<Key, std::vector<std::size_t>>> grouped;
    std::map<Key, std::size_t> at;
    for (std::size_t i = 0; i < r.failure_sets.size(); ++i)
        for (const auto& set : r.failure_sets[i].sets) {
            Key key{set.atoms, set.blocked};
            auto [it, fresh] = at.emplace(key, grouped.size());
            if (fresh)
                grouped.push_back({key, {}});
            grouped[it->second].second.push_back(i);
        }
    std::stable_sort(grouped.begin(), grouped.end(), [](const auto& a, const auto& b) {
        return a.first.first.size() < b.first.first.size();
    });
    for (const auto& [key, where] : grouped) {
        std::string text;
        for (const auto& a : key.first)
            text += (text.empty() ? "" : ", ") + verify::describe(job, a);
        std::string scenarios;
        if (where.size() == r.failure_sets.size() && r.failure_sets.size() > 1)
            scenarios = "every scenario";
        else
            for (std::size_t i : where)
                scenarios += (scenarios.empty() ? "scenario " : "; ") +
                             describe(job, r.failure_sets[i].scenario);
        out << "  {" << text << "}, " << scenarios << ": " << key.second << "\n";
    }
    if (!r.failure_sets_complete)
        out << "  (a search was incomplete: there may be more)\n";
}

} // namespace

// The words of the verdict line, from what the report established.
std::string verdict_words(const verify::VerifyReport& r, const verify::VerifyOptions& o) {
    const bool both = o.explore && o.spin && r.spin;
    std::string words =
        r.ok               ? "all properties hold in every scenario"
        : !r.complete      ? "unknown: a search was incomplete"
        : !r.holds         ? "a property fails"
        : !r.engines_agree ? "the engines disagree"
        // what is left is --strict's: its findings, or none and an incomplete search for them
        : !r.has_findings() ? "unknown: the search for failure sets was incomplete (--strict)"
                            : "single points of failure or failure sets (--strict)";
    if (both && r.spin->complete && r.engines_agree)
        words += " (explore and SPIN agree)";
    else if (both && !r.spin_decided) {
        const std::string spin =
            std::string(r.spin_ran ? "SPIN did not finish" : "SPIN did not run");
        words += r.complete ? " (only the explorer decided: " + spin + ": " + r.spin->note + ")"
                            : " (" + spin + " either: " + r.spin->note + ")";
    }
    if (o.compact && o.explore && r.complete)
        words += " (hash compaction: the probability that the explorer missed a state is at most " +
                 scientific(r.omission_probability) + ")";
    return words;
}

nlohmann::json report_json(const Job& job, const verify::VerifyReport& r, const std::string& file) {
    nlohmann::json js = nlohmann::json::array();
    for (const auto& row : r.scenarios) {
        nlohmann::json engines = nlohmann::json::object();
        for (const auto& e : row.engines) {
            nlohmann::json je{{"holds", e.holds},
                              {"complete", e.complete},
                              {"result", verify::to_string(e.verdict())},
                              {"states", e.states},
                              {"seconds", e.seconds},
                              {"memory_bytes", e.memory_bytes}};
            if (!e.note.empty())
                je["note"] = e.note;
            if (e.engine == verify::Engine::explore) {
                je["transitions"] = e.transitions;
                je["stored_bytes"] = e.stored_bytes;
                je["bytes_per_state"] = e.bytes_per_state();
                je["reductions"] = e.reductions;
                je["omission_probability"] = e.omission_probability;
                je["threads"] = e.threads;
                je["processes"] = e.processes;
                if (!e.complete)
                    je["stopped"] = e.note;
            }
            if (e.counterexample)
                je["counterexample"] = {{"property", verify::to_string(e.counterexample->property)},
                                        {"message", e.counterexample->message},
                                        {"events", events_json(e.counterexample->events)}};
            engines[verify::to_string(e.engine)] = je;
        }
        js.push_back({{"scenario", describe(job, row.scenario)}, {"engines", engines}});
    }
    nlohmann::json sp = nlohmann::json::array();
    for (const auto& p : r.single_points)
        sp.push_back({{"task", std::string(job.id(p.task))},
                      {"scenario", describe(job, p.scenario)},
                      {"why", p.why}});
    nlohmann::json fs = nlohmann::json::array();
    for (const auto& f : r.failure_sets)
        for (const auto& set : f.sets) {
            nlohmann::json atoms = nlohmann::json::array();
            for (const auto& a : set.atoms)
                atoms.push_back(verify::describe(job, a));
            fs.push_back({{"scenario", describe(job, f.scenario)},
                          {"failures", atoms},
                          {"events", events_json(set.events)},
                          {"why", set.blocked}});
        }
    nlohmann::json jspin = nullptr;
    if (r.spin) {
        const auto& spin = *r.spin;
        jspin = {{"holds", spin.holds},
                 {"complete", spin.complete},
                 {"result", !spin.holds     ? "violated"
                            : spin.complete ? "holds"
                                            : "incomplete"},
                 // SPIN established the verdict: it finished, or found a counterexample
                 {"decided", spin.complete || !spin.holds},
                 {"states", spin.states},
                 {"matched", spin.matched},
                 {"transitions", spin.transitions},
                 {"depth", spin.depth},
                 {"seconds", spin.seconds},
                 {"compile_seconds", spin.compile_seconds},
                 {"memory_bytes", spin.memory_bytes},
                 {"states_agree",
                  r.states_compared ? nlohmann::json(r.states_agree) : nlohmann::json()}};
        if (!spin.note.empty())
            jspin["note"] = spin.note;
        if (spin.counterexample)
            jspin["counterexample"] = {
                {"property", verify::to_string(spin.counterexample->property)},
                {"scenario", describe(job, spin.counterexample->scenario)},
                {"message", spin.counterexample->message},
                {"search", spin.failed_search},
                {"events", events_json(spin.counterexample->events)}};
    }
    return {
        {"job", std::string(job.name())},
        {"spin", jspin},
        {"static_errors", r.static_errors},
        {"max_failures", r.max_failures},
        {"holds", r.holds},
        {"complete", r.complete},
        {"engines_agree", r.engines_compared ? nlohmann::json(r.engines_agree) : nlohmann::json()},
        {"scenarios", js},
        {"single_points_of_failure", sp},
        {"single_points_complete", r.single_points_complete},
        {"failure_sets", fs},
        {"failure_sets_complete", r.failure_sets_complete},
        {"findings", diagnostics_json(r.findings, file)},
        {"verdict", r.ok ? "ok" : "failed"},
        {"result", verify::to_string(r.verdict)},
        {"why", r.why}};
}

void report_text(std::ostream& out, const Job& job, const verify::VerifyReport& r,
                 const verify::VerifyOptions& o, const std::string& verdict) {
    out << job.name() << ": " << r.scenarios.size() << " scenario"
        << (r.scenarios.size() == 1 ? "" : "s") << ", up to " << r.max_failures << " failures"
        << (r.actor_loss ? " or losses of optional actors" : "")
        << " a run; properties I1-I7 (README: Verification)\n";
    if (r.static_errors)
        out << "note: `hrcplan check` reports " << r.static_errors << " error"
            << (r.static_errors == 1 ? "" : "s")
            << " in this job; the runs below show what they do\n";
    out << "\n";
    std::size_t width = 10;
    for (const auto& row : r.scenarios)
        width = std::max(width, describe(job, row.scenario).size() + 2);
    out << "  " << std::left << std::setw(static_cast<int>(width)) << "scenario";
    for (const auto& e : r.scenarios.front().engines)
        out << std::setw(34)
            << (std::string(verify::to_string(e.engine)) + ": states, time, verdict");
    out << "\n";
    for (const auto& row : r.scenarios) {
        out << "  " << std::left << std::setw(static_cast<int>(width))
            << describe(job, row.scenario);
        for (const auto& e : row.engines) {
            std::ostringstream cell;
            cell << e.states << ", " << seconds(e.seconds) << ", "
                 << verdict_cell(e.complete, e.holds, e.counterexample);
            out << std::left << std::setw(34) << cell.str();
        }
        out << "\n";
    }
    if (r.spin) {
        const auto& spin = *r.spin;
        bool explore_holds = true;
        for (const auto& row : r.scenarios)
            for (const auto& e : row.engines)
                explore_holds = explore_holds && e.holds;
        std::ostringstream line;
        line << "  spin, every scenario in one model: ";
        if (!spin.complete && spin.states == 0)
            line << "not run: " << spin.note;
        else {
            line << spin.states << " states";
            if (o.explore && spin.holds && explore_holds && r.reduced)
                line << " (not compared: the explorer's reductions stored " << r.explored
                     << "; --no-reduction compares them)";
            else if (o.explore && spin.holds && explore_holds)
                line << (r.states_agree ? " (the explorer's " : " (NOT the explorer's ")
                     << r.explored << " + 2)";
            line << ", " << seconds(spin.seconds) << " (compile " << seconds(spin.compile_seconds)
                 << "), " << verdict_cell(spin.complete, spin.holds, spin.counterexample);
        }
        if (r.spin_ran && !spin.note.empty())
            line << " (" << spin.note << ")";
        out << line.str() << "\n";
    }
    out << "\n";
    if (r.spin && r.spin->counterexample) {
        const auto& c = *r.spin->counterexample;
        out << "spin counterexample (" << r.spin->failed_search << " search), scenario "
            << describe(job, c.scenario) << ": " << verify::to_string(c.property) << " ("
            << verify::describe(c.property) << ") fails:\n  " << c.message
            << "\n  the trail replayed in the core:\n   ";
        print_replay(out, job, c, r.max_failures);
    }
    // the counterexamples: one per failing scenario and engine, replayed in the core
    for (const auto& row : r.scenarios)
        for (const auto& e : row.engines) {
            const std::string engine = verify::to_string(e.engine);
            if (!e.complete && !e.note.empty())
                out << engine << ", scenario " << describe(job, row.scenario) << ": " << e.note
                    << "\n";
            if (!e.counterexample)
                continue;
            const auto& c = *e.counterexample;
            out << engine << " counterexample, scenario " << describe(job, row.scenario) << ": "
                << verify::to_string(c.property) << " (" << verify::describe(c.property)
                << ") fails:\n  " << c.message << "\n  replayed in the core:\n   ";
            print_replay(out, job, c, r.max_failures);
        }
    if (r.single_points.empty())
        out << (r.single_points_complete
                    ? "single points of failure: none\n"
                    : "single points of failure: none found (the search stopped at the time "
                      "bound: incomplete)\n");
    else {
        out << "single points of failure (a non-restorable failure alone blocks the job"
            << (o.strict ? "; errors with --strict" : "; findings, errors with --strict") << "):\n";
        for (const auto& p : r.single_points)
            out << "  " << job.id(p.task) << ", scenario " << describe(job, p.scenario) << ": "
                << p.why << "\n";
    }
    if (!r.single_points.empty() && !r.single_points_complete)
        out << "  (the search stopped at the time bound: there may be more)\n";
    print_failure_sets(out, job, r, o.strict);
    if (!r.engines_agree)
        out << "\nTHE ENGINES DISAGREE: one of them is wrong; please report it\n";
    out << "\nverdict: " << verdict << "\n";
}

} // namespace hrcplan::cli
