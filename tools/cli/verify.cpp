// hrcplan verify FILE: for every scenario of the declared space and every pattern
// of up to K failures, the properties I1-I7 hold, by the core's own explorer and
// by SPIN on the exported Promela model; they must agree. Also the job's single
// points of failure.
#include "cli/commands.hpp"
#include "cli/digest.hpp"
#include "cli/findings.hpp"
#include "cli/report.hpp"
#include "cli/scenario_options.hpp"
#include "cli/verify_report.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/distributed.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/failure_sets.hpp>
#include <hrcplan/verify/spin.hpp>

#include <nlohmann/json.hpp>

#if HRCPLAN_HAVE_MPI
#include "mpi_exchange.hpp"
#endif

#include <atomic>
#include <chrono>
#include <fstream>
#include <mutex>
#include <thread>
#include <unistd.h>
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

// "512M", "4G", "1.5G", "100000000" (bytes)
std::optional<std::size_t> parse_size(const std::string& text) {
    std::size_t used = 0;
    double v = 0;
    try {
        v = std::stod(text, &used);
    } catch (const std::exception&) {
        return std::nullopt;
    }
    std::string unit = text.substr(used);
    double scale = 1;
    if (unit == "K" || unit == "k" || unit == "KB")
        scale = 1e3;
    else if (unit == "M" || unit == "MB")
        scale = 1e6;
    else if (unit == "G" || unit == "GB")
        scale = 1e9;
    else if (unit == "T" || unit == "TB")
        scale = 1e12;
    else if (!unit.empty())
        return std::nullopt;
    if (!(v > 0) || v * scale > 1e18)
        return std::nullopt;
    return static_cast<std::size_t>(v * scale);
}

// The progress line of long searches, on stderr, about once a second: the
// searches running now, their states and speed, and how many scenarios are done.
class Progress {
public:
    Progress(std::ostream& err, bool on, std::size_t scenarios)
        : err_(err), on_(on), total_(scenarios), tty_(&err == &std::cerr && isatty(2)) {}
    void update(std::size_t i, const std::string& scenario, const verify::ExploreProgress& p) {
        if (!on_)
            return;
        std::lock_guard lock(mutex_);
        running_[i] = {scenario, p};
        const auto now = std::chrono::steady_clock::now();
        if (now - last_ < std::chrono::milliseconds(900))
            return;
        last_ = now;
        std::size_t states = 0;
        double rate = 0;
        std::size_t depth = 0, resident = 0;
        for (const auto& [k, v] : running_) {
            states += v.second.states;
            rate += v.second.seconds > 0 ? static_cast<double>(v.second.states) / v.second.seconds : 0;
            depth = std::max(depth, v.second.depth);
            resident = std::max(resident, v.second.resident_bytes);
        }
        std::ostringstream line;
        line << "hrcplan verify: " << done_ << "/" << total_ << " scenarios done; searching "
             << (running_.size() == 1 ? running_.begin()->second.first : std::to_string(running_.size()) + " scenarios")
             << ": " << states << " states, " << static_cast<std::size_t>(rate) << " states/s, depth " << depth << ", "
             << (resident + 500'000) / 1'000'000 << " MB resident";
        if (tty_)
            err_ << "\r" << line.str() << "\033[K" << std::flush;
        else
            err_ << line.str() << "\n" << std::flush;
        printed_ = true;
    }
    void done(std::size_t i) {
        std::lock_guard lock(mutex_);
        running_.erase(i);
        ++done_;
    }
    void finish() {
        if (printed_ && tty_)
            err_ << "\r\033[K" << std::flush;
    }

private:
    std::ostream& err_;
    bool on_;
    std::size_t total_, done_ = 0;
    bool tty_, printed_ = false;
    std::mutex mutex_;
    std::chrono::steady_clock::time_point last_{};
    std::map<std::size_t, std::pair<std::string, verify::ExploreProgress>> running_;
};

// fn(job, i) for every scenario i, on up to `workers` threads at once. Each thread
// gets a job of its own (parsed again from `text`): a state copies its job's
// handle, and threads sharing one would contend for its reference count.
template <class Fn>
void for_each_scenario(const std::string& text, const Job& job, std::size_t count, unsigned workers, Fn fn) {
    const unsigned parallel = static_cast<unsigned>(std::min<std::size_t>(workers, count));
    std::atomic<std::size_t> next{0};
    auto work = [&] {
        std::optional<Job> own;
        if (parallel > 1)
            own = parse_job(text).job;
        const Job& mine = own ? *own : job;
        for (std::size_t i; (i = next.fetch_add(1)) < count;)
            fn(mine, i);
    };
    std::vector<std::thread> pool;
    for (unsigned w = 1; w < parallel; ++w)
        pool.emplace_back(work);
    work();
    for (auto& t : pool)
        t.join();
}

struct Verify : Command {
    std::string file;
    std::string engine = "both";
    int max_failures = 2;
    bool json = false, strict = false, no_loss = false;
    ScenarioOptions only;
    std::string work_dir, html;
    bool compact = false, no_reduction = false, no_progress = false, spin_bitstate = false;
    unsigned threads = 0;
    std::string max_memory;
    bool mpi = false;
    verify::Exchange* group = nullptr; ///< --mpi: the processes of this search

    int run(std::ostream& out, std::ostream& err) override {
        if (!mpi)
            return verify(out, err);
#if HRCPLAN_HAVE_MPI
        if (engine != "explore") {
            err << "hrcplan: --mpi spreads the explorer's search: add --engine explore\n";
            return usage;
        }
        verify::MpiSession session;
        auto world = verify::mpi_exchange();
        group = world.get();
        if (world->rank() == 0)
            return verify(out, err);
        // the other processes search their part and say nothing: rank 0 reports
        std::ostringstream quiet_out, quiet_err;
        html.clear();
        return verify(quiet_out, quiet_err);
#else
        err << "hrcplan: --mpi: this hrcplan was built without Open MPI (tools/setup.sh installs libopenmpi-dev and "
               "openmpi-bin; then rebuild)\n";
        return usage;
#endif
    }

    int verify(std::ostream& out, std::ostream& err) {
        if (!html.empty())
            if (auto why = wrong_extension("--html", html, {"html", "htm"})) {
                err << "hrcplan: " << *why << "\n";
                return usage;
            }
        LoadedJob loaded = load_job(file, err);
        if (!loaded.job)
            return loaded.exit;
        const Job& job = *loaded.job;
        // the static checks' errors are reported, and the runs show what they mean
        Diagnostics static_checks = verify::check_job(job);
        std::size_t static_errors = static_checks.error_count();
        std::vector<Scenario> space;
        if (!only.levels.empty() || !only.without.empty()) {
            auto s = only.scenario(job);
            if (!s.ok()) {
                err << "hrcplan: " << s.error().message << "\n";
                return usage;
            }
            space.push_back(s.value());
        } else {
            space = scenario_space(job, 4096);
            if (space.empty()) {
                err << "hrcplan: the scenario space is too large to enumerate; choose one with --level/--without\n";
                return usage;
            }
        }
        const bool use_explore = engine == "both" || engine == "explore";
        const bool use_spin = engine == "both" || engine == "spin";
        if (use_spin)
            if (auto missing = verify::spin_missing()) {
                err << "hrcplan: " << *missing << "; or choose --engine explore\n";
                return usage;
            }
        verify::ExploreOptions eo;
        eo.max_failures = max_failures;
        eo.actor_loss = !no_loss;
        eo.compact = compact;
        eo.symmetry = !no_reduction;
        if (!max_memory.empty()) {
            auto bytes = parse_size(max_memory);
            if (!bytes) {
                err << "hrcplan: --max-memory " << max_memory << ": expected a size such as 512M or 4G\n";
                return usage;
            }
            eo.max_memory = *bytes;
        }
        using Row = ScenarioRow;
        std::vector<Row> rows(space.size());
        for (std::size_t i = 0; i < space.size(); ++i)
            rows[i].scenario = space[i];
        bool all_hold = true, all_complete = true, disagree = false;
        if (use_explore) {
            // scenarios in parallel, one worker each; a single scenario gets every worker
            const unsigned workers = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
            const unsigned parallel = static_cast<unsigned>(std::min<std::size_t>(workers, space.size()));
            eo.threads = space.size() >= workers ? 1 : workers / parallel;
            Progress progress(err, !no_progress, space.size());
            // --mpi: one scenario after the other, each over every process, in the same order everywhere
            for_each_scenario(loaded.text, job, space.size(), group ? 1u : workers, [&](const Job& mine, std::size_t i) {
                {
                    verify::ExploreOptions o = eo;
                    o.progress = [&, i](const verify::ExploreProgress& p) { progress.update(i, describe(job, space[i]), p); };
                    if (group)
                        o.threads = 1;
                    auto r = group ? verify::explore_distributed(mine, space[i], o, *group)
                                   : verify::explore(mine, space[i], o);
                    progress.done(i);
                    EngineRun e;
                    e.engine = "explore";
                    e.complete = r.complete;
                    e.holds = !r.violation.has_value();
                    e.states = r.states;
                    e.seconds = r.seconds;
                    e.memory = r.memory_bytes;
                    e.cex = r.violation;
                    e.note = r.stopped;
                    e.transitions = r.transitions;
                    e.stored_bytes = r.stored_bytes;
                    if (r.symmetry_classes)
                        e.reductions.push_back("symmetry");
                    if (r.compact)
                        e.reductions.push_back("hash-compaction");
                    e.omission_probability = r.omission_probability;
                    e.threads = r.threads;
                    e.processes = group ? group->size() : 1;
                    rows[i].runs.push_back(std::move(e));
                }
            });
            progress.finish();
        }
        for (const Row& row : rows)
            for (const auto& e : row.runs) {
                all_hold = all_hold && e.holds;
                all_complete = all_complete && e.complete;
            }
        // SPIN: one model, the environment choosing the scenario
        std::optional<verify::SpinResult> spin;
        std::size_t explored = 0;
        bool explore_holds = true;
        for (const auto& row : rows)
            for (const auto& e : row.runs)
                if (e.engine == "explore") {
                    explored += e.states;
                    explore_holds = explore_holds && e.holds;
                }
        bool states_agree = true;
        bool spin_ran = false;
        bool reduced = false;
        double omission = 0;
        for (const auto& row : rows)
            for (const auto& e : row.runs) {
                reduced = reduced || !e.reductions.empty();
                omission += e.omission_probability;
            }
        if (use_spin) {
            verify::SpinOptions so;
            so.max_failures = max_failures;
            so.actor_loss = !no_loss;
            so.work_dir = work_dir;
            so.storage = spin_bitstate ? verify::SpinOptions::Storage::bitstate
                         : compact     ? verify::SpinOptions::Storage::hash_compact
                                       : verify::SpinOptions::Storage::collapse;
            spin = verify::spin_verify(job, space, so);
            // SPIN that could not run (a model beyond its limits, a compile error)
            // established nothing: with the explorer beside it, the explorer decides
            spin_ran = spin->complete || spin->states > 0;
            if (spin_ran || !use_explore) {
                all_hold = all_hold && spin->holds;
                all_complete = all_complete && spin->complete;
            }
            if (use_explore && spin->complete) {
                disagree = disagree || spin->holds != explore_holds;
                // where both hold, SPIN stores the explorer's states plus two (README)
                // (only where the explorer stored the abstraction's own states: no symmetry, no compaction)
                states_agree = !(spin->holds && explore_holds) || reduced || spin->states == explored + 2;
                disagree = disagree || !states_agree;
            }
        }
        auto spof = verify::single_points_of_failure(job, space);
        std::vector<verify::FailureSetsResult> failure_sets(space.size());
        std::size_t failure_set_count = 0;
        bool failure_sets_complete = true;
        {
            // scenarios in parallel, as for the explorer
            const unsigned workers = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
            // --mpi: rank 0 alone (the others report nothing); each scenario's sets are one search
            if (!group || group->rank() == 0)
                for_each_scenario(loaded.text, job, space.size(), workers, [&](const Job& mine, std::size_t i) {
                    failure_sets[i] = verify::minimal_failure_sets(mine, space[i], eo);
                });
        }
        for (const auto& r : failure_sets) {
            failure_set_count += r.sets.size();
            failure_sets_complete = failure_sets_complete && r.complete;
        }
        const bool findings = !spof.empty() || failure_set_count > 0;
        // every finding at the task it is about, as diagnostics (stderr; in --json, "findings")
        VerifyFindings located{&job, strict, {}};
        for (const auto& row : rows)
            for (const auto& e : row.runs)
                if (e.cex)
                    located.counterexample(e.engine, row.scenario, *e.cex);
        if (spin && spin->counterexample)
            located.counterexample("spin", spin->counterexample->scenario, *spin->counterexample);
        for (const auto& p : spof)
            located.single_point(p);
        for (const auto& r : failure_sets)
            for (const auto& set : r.sets)
                located.failure_set(r.scenario, set);
        const bool ok_verdict = all_hold && all_complete && !disagree && !(strict && findings);
        const std::string verdict_words =
            std::string(ok_verdict       ? "all properties hold in every scenario"
                        : !all_complete ? "unknown: a search was incomplete"
                        : !all_hold     ? "a property fails"
                        : disagree      ? "the engines disagree"
                                        : "single points of failure or failure sets (--strict)") +
            (use_explore && use_spin && spin->complete && !disagree ? " (explore and SPIN agree)"
             : use_explore && use_spin && !spin_ran
                 ? " (only the explorer decided: SPIN did not run: " + spin->note + ")"
                 : "") +
            (compact && use_explore && all_complete ? " (hash compaction: the probability that the explorer missed a state is at most " + scientific(omission) + ")" : "");
        if (!html.empty()) {
            VerifyReport rep;
            rep.file = display_name(file);
            rep.sha256 = sha256_hex(loaded.text);
            rep.options = "--engine " + engine + " --max-failures " + std::to_string(max_failures) +
                          (no_loss ? " --no-actor-loss" : "") + (strict ? " --strict" : "") +
                          (compact ? " --compact" : "") + (no_reduction ? " --no-reduction" : "") +
                          (spin_bitstate ? " --spin-bitstate" : "") + (mpi ? " --mpi" : "");
            for (const auto& l : only.levels)
                rep.options += " --level " + l;
            for (const auto& w : only.without)
                rep.options += " --without " + w;
            rep.max_failures = max_failures;
            rep.actor_loss = !no_loss;
            rep.strict = strict;
            rep.static_errors = static_errors;
            rep.rows = rows;
            rep.spin = spin;
            rep.explored = use_explore ? explored : 0;
            rep.states_agree = states_agree;
            rep.disagree = disagree;
            rep.all_hold = all_hold;
            rep.all_complete = all_complete;
            rep.verdict_ok = ok_verdict;
            rep.single_points = spof;
            rep.failure_sets = failure_sets;
            rep.verdict = verdict_words;
            std::ofstream f(html);
            f << verify_html(job, rep);
            if (!f) {
                err << "hrcplan: cannot write " << html << "\n";
                return usage;
            }
        }
        if (json) {
            nlohmann::json js = nlohmann::json::array();
            for (const auto& row : rows) {
                nlohmann::json engines = nlohmann::json::object();
                for (const auto& e : row.runs) {
                    nlohmann::json je{{"holds", e.holds},     {"complete", e.complete}, {"states", e.states},
                                      {"seconds", e.seconds}, {"memory_bytes", e.memory}};
                    if (!e.note.empty())
                        je["note"] = e.note;
                    if (e.engine == "explore") {
                        je["transitions"] = e.transitions;
                        je["stored_bytes"] = e.stored_bytes;
                        je["bytes_per_state"] = e.states ? static_cast<double>(e.stored_bytes) / static_cast<double>(e.states) : 0.0;
                        je["reductions"] = e.reductions;
                        je["omission_probability"] = e.omission_probability;
                        je["threads"] = e.threads;
                        je["processes"] = e.processes;
                        if (!e.complete)
                            je["stopped"] = e.note;
                    }
                    if (e.cex) {
                        nlohmann::json events = nlohmann::json::array();
                        for (const auto& ev : e.cex->events)
                            events.push_back(describe(ev));
                        je["counterexample"] = {{"property", verify::to_string(e.cex->property)},
                                                {"message", e.cex->message},
                                                {"events", events}};
                    }
                    engines[e.engine] = je;
                }
                js.push_back({{"scenario", describe(job, row.scenario)}, {"engines", engines}});
            }
            nlohmann::json sp = nlohmann::json::array();
            for (const auto& p : spof)
                sp.push_back({{"task", std::string(job.id(p.task))},
                              {"scenario", describe(job, p.scenario)},
                              {"why", p.why}});
            nlohmann::json fs = nlohmann::json::array();
            for (const auto& r : failure_sets)
                for (const auto& set : r.sets) {
                    nlohmann::json atoms = nlohmann::json::array(), events = nlohmann::json::array();
                    for (const auto& a : set.atoms)
                        atoms.push_back(verify::describe(job, a));
                    for (const auto& ev : set.events)
                        events.push_back(describe(ev));
                    fs.push_back({{"scenario", describe(job, r.scenario)},
                                  {"failures", atoms},
                                  {"events", events},
                                  {"why", set.blocked}});
                }
            nlohmann::json jspin = nullptr;
            if (spin) {
                jspin = {{"holds", spin->holds},           {"complete", spin->complete},
                         {"states", spin->states},         {"matched", spin->matched},
                         {"transitions", spin->transitions}, {"depth", spin->depth},
                         {"seconds", spin->seconds},       {"compile_seconds", spin->compile_seconds},
                         {"memory_bytes", spin->memory_bytes}, {"states_agree", states_agree}};
                if (!spin->note.empty())
                    jspin["note"] = spin->note;
                if (spin->counterexample) {
                    nlohmann::json events = nlohmann::json::array();
                    for (const auto& ev : spin->counterexample->events)
                        events.push_back(describe(ev));
                    jspin["counterexample"] = {{"property", verify::to_string(spin->counterexample->property)},
                                               {"scenario", describe(job, spin->counterexample->scenario)},
                                               {"message", spin->counterexample->message},
                                               {"search", spin->failed_search},
                                               {"events", events}};
                }
            }
            out << nlohmann::json{{"job", std::string(job.name())},
                                  {"spin", jspin},
                                  {"static_errors", static_errors},
                                  {"max_failures", max_failures},
                                  {"holds", all_hold},
                                  {"complete", all_complete},
                                  {"engines_agree", !disagree},
                                  {"scenarios", js},
                                  {"single_points_of_failure", sp},
                                  {"failure_sets", fs},
                                  {"failure_sets_complete", failure_sets_complete},
                                  {"findings", diagnostics_json(located.diagnostics, display_name(file))},
                                  {"verdict", ok_verdict ? "ok" : "failed"}}
                       .dump(2)
                << "\n";
            return ok_verdict ? ok : failed;
        }
        out << job.name() << ": " << rows.size() << " scenario" << (rows.size() == 1 ? "" : "s") << ", up to "
            << max_failures << " failures" << (no_loss ? "" : " or losses of optional actors")
            << " a run; properties I1-I7 (README: Verification)\n";
        if (static_errors)
            out << "note: `hrcplan check` reports " << static_errors << " error" << (static_errors == 1 ? "" : "s")
                << " in this job; the runs below show what they do\n";
        out << "\n";
        std::size_t width = 10;
        for (const auto& row : rows)
            width = std::max(width, describe(job, row.scenario).size() + 2);
        out << "  " << std::left << std::setw(static_cast<int>(width)) << "scenario";
        for (const auto& e : rows.front().runs)
            out << std::setw(34) << (e.engine + ": states, time, verdict");
        out << "\n";
        for (const auto& row : rows) {
            out << "  " << std::left << std::setw(static_cast<int>(width)) << describe(job, row.scenario);
            for (const auto& e : row.runs) {
                std::string verdict = !e.complete ? "INCOMPLETE" : e.holds ? "all hold" : std::string("FAILS ") +
                                                                                             (e.cex ? verify::to_string(e.cex->property) : "?");
                std::ostringstream cell;
                cell << e.states << ", " << seconds(e.seconds) << ", " << verdict;
                out << std::left << std::setw(34) << cell.str();
            }
            out << "\n";
        }
        if (spin) {
            std::ostringstream line;
            line << "  spin, every scenario in one model: ";
            if (!spin->complete && spin->states == 0)
                line << "not run: " << spin->note;
            else {
                line << spin->states << " states";
                if (use_explore && spin->holds && explore_holds && reduced)
                    line << " (not compared: the explorer's reductions stored " << explored
                         << "; --no-reduction compares them)";
                else if (use_explore && spin->holds && explore_holds)
                    line << (states_agree ? " (the explorer's " : " (NOT the explorer's ") << explored << " + 2)";
                line << ", " << seconds(spin->seconds) << " (compile " << seconds(spin->compile_seconds) << "), "
                     << (!spin->complete ? "INCOMPLETE" : spin->holds ? "all hold"
                                                                    : std::string("FAILS ") +
                                                                          (spin->counterexample ? verify::to_string(spin->counterexample->property) : "?"));
            }
            if (spin_ran && !spin->note.empty())
                line << " (" << spin->note << ")";
            out << line.str() << "\n";
        }
        out << "\n";
        if (spin && spin->counterexample) {
            const auto& c = *spin->counterexample;
            out << "spin counterexample (" << spin->failed_search << " search), scenario " << describe(job, c.scenario)
                << ": " << verify::to_string(c.property) << " (" << verify::describe(c.property) << ") fails:\n  "
                << c.message << "\n  the trail replayed in the core:\n   step  event" << std::string(30, ' ')
                << "then started\n";
            auto rep = verify::replay_events(job, c.scenario, c.events, max_failures);
            for (const auto& l : rep.lines)
                out << "   " << l << "\n";
            if (rep.finished)
                out << "   the final task is done\n";
            else if (rep.blocked)
                out << "   blocked: " << *rep.blocked << "\n";
            out << "\n";
        }
        // the counterexamples: one per failing scenario and engine, replayed in the core
        for (const auto& row : rows)
            for (const auto& e : row.runs) {
                if (!e.complete && !e.note.empty())
                    out << e.engine << ", scenario " << describe(job, row.scenario) << ": " << e.note << "\n";
                if (!e.cex)
                    continue;
                const auto& c = *e.cex;
                out << e.engine << " counterexample, scenario " << describe(job, row.scenario) << ": "
                    << verify::to_string(c.property) << " (" << verify::describe(c.property) << ") fails:\n  "
                    << c.message << "\n  replayed in the core:\n   step  event" << std::string(30, ' ')
                    << "then started\n";
                auto rep = verify::replay_events(job, row.scenario, c.events, max_failures);
                for (const auto& l : rep.lines)
                    out << "   " << l << "\n";
                if (rep.finished)
                    out << "   the final task is done\n";
                else if (rep.blocked)
                    out << "   blocked: " << *rep.blocked << "\n";
                out << "\n";
            }
        if (spof.empty())
            out << "single points of failure: none\n";
        else {
            out << "single points of failure (a non-restorable failure alone blocks the job"
                << (strict ? "; errors with --strict" : "; findings, errors with --strict") << "):\n";
            for (const auto& p : spof)
                out << "  " << job.id(p.task) << ", scenario " << describe(job, p.scenario) << ": " << p.why << "\n";
        }
        if (failure_set_count == 0)
            out << "minimal failure sets (up to " << max_failures << "): none"
                << (failure_sets_complete ? "" : " found (the search was incomplete)") << "\n";
        else {
            out << "minimal failure sets (up to " << max_failures << " failures of any kind that block the job"
                << (strict ? "; errors with --strict" : "; findings, errors with --strict") << "):\n";
            // each set once, with the scenarios where it blocks (smallest sets first)
            // (sets with the same reason: the reason names the scenario's absent actors)
            using Key = std::pair<std::vector<verify::FailureAtom>, std::string>;
            std::vector<std::pair<Key, std::vector<std::size_t>>> grouped;
            std::map<Key, std::size_t> at;
            for (std::size_t i = 0; i < failure_sets.size(); ++i)
                for (const auto& set : failure_sets[i].sets) {
                    Key key{set.atoms, set.blocked};
                    auto [it, fresh] = at.emplace(key, grouped.size());
                    if (fresh)
                        grouped.push_back({key, {}});
                    grouped[it->second].second.push_back(i);
                }
            std::stable_sort(grouped.begin(), grouped.end(),
                             [](const auto& a, const auto& b) { return a.first.first.size() < b.first.first.size(); });
            for (const auto& [key, where] : grouped) {
                const auto& atoms = key.first;
                std::string text;
                for (const auto& a : atoms)
                    text += (text.empty() ? "" : ", ") + verify::describe(job, a);
                std::string scenarios;
                if (where.size() == failure_sets.size() && failure_sets.size() > 1)
                    scenarios = "every scenario";
                else
                    for (std::size_t i : where)
                        scenarios += (scenarios.empty() ? "scenario " : "; ") + describe(job, failure_sets[i].scenario);
                out << "  {" << text << "}, " << scenarios << ": " << key.second << "\n";
            }
            if (!failure_sets_complete)
                out << "  (a search was incomplete: there may be more)\n";
        }
        if (disagree)
            out << "\nTHE ENGINES DISAGREE: one of them is wrong; please report it\n";
        out << "\nverdict: " << verdict_words << "\n";
        err << render(located.diagnostics, display_name(file), loaded.text);
        return ok_verdict ? ok : failed;
    }
};

} // namespace

std::unique_ptr<Command> add_verify(CLI::App& app) {
    auto cmd = std::make_unique<Verify>();
    cmd->app = app.add_subcommand("verify", "Prove I1-I7 for every scenario and up to K failures (explorer and SPIN)");
    cmd->app->add_option("file", cmd->file, "job file (- reads standard input)")->required();
    cmd->app->add_option("--engine", cmd->engine, "explore (the core's own explorer), spin, or both (default)")
        ->check(CLI::IsMember({"explore", "spin", "both"}));
    cmd->app->add_option("--max-failures", cmd->max_failures, "K: failures and losses of one run (default 2)")
        ->check(CLI::Range(0, 8));
    cmd->app->add_flag("--no-actor-loss", cmd->no_loss, "optional actors stay for the whole run");
    cmd->app->add_flag("--strict", cmd->strict, "single points of failure and minimal failure sets are errors");
    cmd->app->add_flag("--json", cmd->json, "write the report as JSON");
    cmd->only.add_to(*cmd->app);
    cmd->app->add_flag("--compact", cmd->compact,
                       "hash compaction: the explorer stores 64-bit fingerprints instead of states (8 bytes a state; "
                       "the probability that a state was missed is reported), SPIN's pan is built with -DHC4");
    cmd->app->add_flag("--spin-bitstate", cmd->spin_bitstate,
                       "SPIN: bitstate search (-DBITSTATE) for what exact search cannot hold; a clean result is "
                       "reported incomplete (coverage is not exhaustive)");
    cmd->app->add_flag("--no-reduction", cmd->no_reduction,
                       "explorer: no symmetry reduction between interchangeable actors (then SPIN's state count "
                       "is compared with the explorer's)");
    cmd->app->add_option("-j,--threads", cmd->threads,
                         "explorer: worker threads (default: every core; scenarios in parallel, or one scenario's "
                         "levels when there are fewer scenarios than cores)")
        ->check(CLI::Range(1, 256));
    cmd->app->add_flag("--mpi", cmd->mpi,
#if HRCPLAN_HAVE_MPI
                       "with --engine explore: spread each scenario's search over the processes that mpirun "
                       "started (Open MPI: mpirun -np N hrcplan verify FILE --engine explore --mpi); rank 0 reports"
#else
                       "not available: this hrcplan was built without Open MPI (tools/setup.sh installs it; rebuild)"
#endif
    );
    cmd->app->add_option("--max-memory", cmd->max_memory,
                         "explorer: stop with an incomplete verdict past this resident memory, e.g. 2G or 512M "
                         "(default: half of the machine's memory, within ulimit -v)");
    cmd->app->add_flag("--no-progress", cmd->no_progress,
                       "no progress line on stderr (printed about once a second during long searches)");
    cmd->app->add_option("--work-dir", cmd->work_dir, "keep SPIN's files here (model.pml, pan.c, trails)");
    cmd->app->add_option("--html", cmd->html,
                         "also write a self-contained HTML report to PATH: the graph, scenarios by engine and by "
                         "property, counterexamples as timelines");
    return cmd;
}

} // namespace hrcplan::cli
