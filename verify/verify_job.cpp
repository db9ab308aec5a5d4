// verify_job: every scenario by the explorer and SPIN, their agreement, the
// single points of failure and the minimal failure sets, as one report.
#include <hrcplan/verify/verify_job.hpp>

#include <hrcplan/detail/job_data.hpp>
#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/distributed.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>

namespace hrcplan::verify {

const char* to_string(Verdict v) noexcept {
    switch (v) {
    case Verdict::holds:
        return "holds";
    case Verdict::violated:
        return "violated";
    case Verdict::incomplete:
        return "incomplete";
    }
    return "?";
}

const char* to_string(Engine e) noexcept {
    return e == Engine::explore ? "explore" : "spin";
}

Verdict EngineResult::verdict() const noexcept {
    if (!holds && counterexample)
        return Verdict::violated;
    if (!complete || !holds)
        return Verdict::incomplete;
    return Verdict::holds;
}

double EngineResult::bytes_per_state() const noexcept {
    return states ? static_cast<double>(stored_bytes) / static_cast<double>(states) : 0.0;
}

bool VerifyReport::has_findings() const noexcept {
    if (!single_points.empty())
        return true;
    for (const auto& r : failure_sets)
        if (!r.sets.empty())
            return true;
    return false;
}

std::vector<FoundCounterexample> VerifyReport::counterexamples() const {
    std::vector<FoundCounterexample> out;
    for (const auto& row : scenarios)
        for (const auto& e : row.engines)
            if (e.counterexample)
                out.push_back({to_string(e.engine), &*e.counterexample});
    if (spin && spin->counterexample)
        out.push_back({"spin", &*spin->counterexample});
    return out;
}

namespace {

std::optional<TaskId> job_task(const Job& job, std::string_view name) {
    auto t = job.find(name.substr(0, name.find('.')));
    if (t && job.block_of(*t) == no_block)
        return t;
    return std::nullopt;
}

} // namespace

TaskId counterexample_task(const Job& job, const Counterexample& c) {
    for (auto it = c.events.rbegin(); it != c.events.rend(); ++it)
        if (const auto* f = std::get_if<Failed>(&*it))
            if (auto t = job_task(job, f->task))
                return *t;
    // the first word of the message that names a task of the job
    const std::string& m = c.message;
    auto word = [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '.';
    };
    for (std::size_t i = 0; i < m.size();) {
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

namespace {

// fn(job, i) for every scenario i, on up to `workers` threads at once. Each
// thread gets a copy of the job's data of its own: a state copies its job's
// handle, and threads sharing one would contend for its reference count.
template <class Fn>
void for_each_scenario(const Job& job, std::size_t count, unsigned workers, Fn fn) {
    const auto parallel = static_cast<unsigned>(std::min<std::size_t>(workers, count));
    std::atomic<std::size_t> next{0};
    auto work = [&] {
        std::optional<Job> own;
        if (parallel > 1)
            own = detail::make_job(std::make_shared<const detail::JobData>(detail::data_of(job)));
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

EngineResult explorer_result(const ExploreResult& r, int processes) {
    EngineResult e;
    e.engine = Engine::explore;
    e.complete = r.complete;
    e.holds = !r.violation.has_value();
    e.states = r.states;
    e.seconds = r.seconds;
    e.memory_bytes = r.memory_bytes;
    e.counterexample = r.violation;
    e.note = r.stopped;
    e.transitions = r.transitions;
    e.stored_bytes = r.stored_bytes;
    if (r.symmetry_classes)
        e.reductions.push_back("symmetry");
    if (r.dead_tasks)
        e.reductions.push_back("dead-tasks");
    if (r.compact)
        e.reductions.push_back("hash-compaction");
    e.omission_probability = r.omission_probability;
    e.threads = r.threads;
    e.processes = processes;
    return e;
}

// every finding at the task it is about, as diagnostics
void locate_findings(const Job& job, bool strict, VerifyReport& report) {
    Diagnostics& ds = report.findings;
    auto counterexample = [&](const std::string& engine, const Counterexample& c) {
        ds.error("counterexample",
                 std::string(to_string(c.property)) + " (" + describe(c.property) +
                     ") fails in scenario " + describe(job, c.scenario) + " (" + engine +
                     "): " + c.message,
                 job.pos(counterexample_task(job, c)));
    };
    auto finding = [&](const char* code, const std::string& message, SourcePos pos) {
        if (strict)
            ds.error(code, message, pos);
        else
            ds.warning(code, message, pos);
    };
    for (const auto& row : report.scenarios)
        for (const auto& e : row.engines)
            if (e.counterexample)
                counterexample(to_string(e.engine), *e.counterexample);
    if (report.spin && report.spin->counterexample)
        counterexample("spin", *report.spin->counterexample);
    for (const auto& p : report.single_points)
        finding("single-point-of-failure",
                std::string(job.id(p.task)) + " is a single point of failure in scenario " +
                    describe(job, p.scenario) + ": " + p.why,
                job.pos(p.task));
    for (const auto& r : report.failure_sets)
        for (const auto& set : r.sets) {
            std::string text;
            SourcePos pos;
            for (const auto& a : set.atoms) {
                text += (text.empty() ? "" : ", ") + describe(job, a);
                if (!pos.known() && a.task != no_task)
                    pos = job.pos(a.task);
            }
            finding("failure-set",
                    "failure set {" + text + "} blocks the job in scenario " +
                        describe(job, r.scenario) + ": " + set.blocked,
                    pos);
        }
}

void run_explorer(const Job& job, const std::vector<Scenario>& space, const VerifyOptions& options,
                  const ExploreOptions& eo, VerifyReport& report) {
    // scenarios in parallel, one worker each; a single scenario gets every worker
    const unsigned workers =
        options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
    const auto parallel = static_cast<unsigned>(std::min<std::size_t>(workers, space.size()));
    ExploreOptions base = eo;
    base.threads = space.size() >= workers ? 1 : workers / std::max(1u, parallel);
    if (options.group)
        base.threads = 1;
    const std::size_t total = space.size();
    // the distributed mode: one scenario after the other, each over every process,
    // in the same order everywhere
    for_each_scenario(
        job, total, options.group ? 1u : workers, [&](const Job& mine, std::size_t i) {
            ExploreOptions o = base;
            if (options.progress)
                o.progress = [&options, i, total](const ExploreProgress& p) {
                    options.progress(VerifyProgress{i, total, false, p});
                };
            auto r = options.group ? explore_distributed(mine, space[i], o, *options.group)
                                   : explore(mine, space[i], o);
            if (options.progress)
                options.progress(VerifyProgress{i, total, true, {}});
            report.scenarios[i].engines.push_back(
                explorer_result(r, options.group ? options.group->size() : 1));
        });
}

void run_spin(const Job& job, const std::vector<Scenario>& space, const VerifyOptions& options,
              std::chrono::steady_clock::time_point deadline, double explorer_seconds,
              VerifyReport& report) {
    using Clock = std::chrono::steady_clock;
    SpinOptions so;
    so.deadline = deadline;
    // SPIN's budget beside the explorer (docs/verification.md#spins-budget)
    if (options.explore) {
        double budget = 0;
        std::string name;
        char buf[96];
        if (options.spin_budget_seconds > 0) {
            budget = options.spin_budget_seconds;
            std::snprintf(buf, sizeof buf, "its budget (--spin-budget %gs)", budget);
            name = buf;
        } else if (options.spin_budget_factor > 0) {
            budget =
                std::max(options.spin_budget_floor, options.spin_budget_factor * explorer_seconds);
            std::snprintf(buf, sizeof buf,
                          "its budget of %.0f s (--spin-budget: %gx the explorer's %.1f s, at "
                          "least %g s)",
                          budget, options.spin_budget_factor, explorer_seconds,
                          options.spin_budget_floor);
            name = buf;
        }
        if (budget > 0) {
            const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                  std::chrono::duration<double>(budget));
            if (until < so.deadline) {
                so.deadline = until;
                so.deadline_name = name;
            }
        }
    }
    so.max_failures = options.max_failures;
    so.actor_loss = options.actor_loss;
    so.work_dir = options.spin_work_dir;
    if (options.spin_max_depth)
        so.max_depth = options.spin_max_depth;
    so.storage = options.spin_bitstate ? SpinOptions::Storage::bitstate
                 : options.compact     ? SpinOptions::Storage::hash_compact
                                       : SpinOptions::Storage::collapse;
    so.rewrite_model = options.spin_model_fault;
    report.spin = spin_verify(job, space, so);
    const SpinResult& spin = *report.spin;
    bool explore_holds = true;
    for (const auto& row : report.scenarios)
        for (const auto& e : row.engines)
            explore_holds = explore_holds && e.holds;
    // SPIN that did not finish (a model beyond its limits, a compile error, its
    // memory, the time bound) established no "holds": with the explorer beside it,
    // the explorer decides. A counterexample it found counts all the same.
    report.spin_ran = spin.complete || spin.states > 0;
    report.spin_decided = spin.complete || !spin.holds || !options.explore;
    if (report.spin_decided) {
        report.holds = report.holds && spin.holds;
        report.complete = report.complete && spin.complete;
    }
    if (options.explore && spin.complete) {
        report.engines_compared = true;
        bool disagree = spin.holds != explore_holds;
        // where both hold, SPIN stores the explorer's states plus two
        // (docs/semantics.md#16-the-promela-export-in-brief), where
        // the explorer stored the abstraction's own states: no symmetry, no compaction
        report.states_compared = spin.holds && explore_holds && !report.reduced;
        report.states_agree = !report.states_compared || spin.states == report.explored + 2;
        report.engines_agree = !disagree && report.states_agree;
    }
}

} // namespace

VerifyReport verify_job(const Job& job, const VerifyOptions& options) {
    using Clock = std::chrono::steady_clock;
    const Clock::time_point deadline =
        options.max_seconds > 0
            ? Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(options.max_seconds))
            : Clock::time_point::max();
    VerifyReport report;
    report.max_failures = options.max_failures;
    report.actor_loss = options.actor_loss;
    // the static checks' errors are reported, and the runs show what they do
    report.static_errors = static_error_count(job, deadline);
    std::vector<Scenario> space =
        options.scenarios.empty() ? scenario_space(job, options.max_scenarios) : options.scenarios;
    if (space.empty()) {
        report.holds = true;
        report.complete = false;
        report.verdict = Verdict::incomplete;
        report.why = "the scenario space is too large to enumerate (more than " +
                     std::to_string(options.max_scenarios) + " scenarios)";
        report.ok = false;
        return report;
    }
    report.scenarios.resize(space.size());
    for (std::size_t i = 0; i < space.size(); ++i)
        report.scenarios[i].scenario = space[i];

    ExploreOptions eo;
    eo.max_failures = options.max_failures;
    eo.actor_loss = options.actor_loss;
    eo.compact = options.compact;
    eo.symmetry = options.symmetry;
    eo.dead_tasks = options.dead_tasks;
    eo.max_memory = options.max_memory;
    eo.max_states = options.max_states;
    eo.deadline = deadline;
    eo.core = options.core;
    const Clock::time_point explorer_began = Clock::now();
    if (options.explore)
        run_explorer(job, space, options, eo, report);
    const double explorer_seconds =
        std::chrono::duration<double>(Clock::now() - explorer_began).count();
    for (const auto& row : report.scenarios)
        for (const auto& e : row.engines) {
            report.holds = report.holds && e.holds;
            report.complete = report.complete && e.complete;
            report.explored += e.states;
            report.reduced = report.reduced || !e.reductions.empty();
            report.omission_probability += e.omission_probability;
        }
    if (options.spin)
        run_spin(job, space, options, deadline, explorer_seconds, report);

    if (options.failure_sets) {
        report.single_points =
            single_points_of_failure(job, space, deadline, report.single_points_complete);
        report.failure_sets.resize(space.size());
        const unsigned workers =
            options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
        // the distributed mode: rank 0 alone; each scenario's sets are one search
        if (!options.group || options.group->rank() == 0)
            for_each_scenario(job, space.size(), workers, [&](const Job& mine, std::size_t i) {
                report.failure_sets[i] = minimal_failure_sets(mine, space[i], eo);
            });
        for (const auto& r : report.failure_sets)
            report.failure_sets_complete = report.failure_sets_complete && r.complete;
    }
    locate_findings(job, options.strict, report);

    if (!report.holds) {
        report.verdict = Verdict::violated;
    } else if (!report.complete || !report.engines_agree) {
        report.verdict = Verdict::incomplete;
        if (!report.engines_agree)
            report.why = "the engines disagree: one of them is wrong";
        for (const auto& row : report.scenarios)
            for (const auto& e : row.engines)
                if (report.why.empty() && !e.complete)
                    report.why = std::string(to_string(e.engine)) + ", scenario " +
                                 describe(job, row.scenario) + ": " + e.note;
        if (report.why.empty() && report.spin && !report.spin->complete)
            report.why = "spin: " + report.spin->note;
    } else {
        report.verdict = Verdict::holds;
    }
    // --strict asks that no failure set blocks the job: a search for them that stopped
    // early establishes none of that, whatever it found
    const bool strict_undecided = options.strict && options.failure_sets &&
                                  (!report.failure_sets_complete || !report.single_points_complete);
    if (strict_undecided && report.why.empty())
        report.why = !report.single_points_complete
                         ? "--strict: the search for single points of failure stopped at the time "
                           "bound, so there may be some it did not meet"
                         : "--strict: the search for minimal failure sets was incomplete, so there "
                           "may be sets it did not meet";
    report.ok = report.holds && report.complete && report.engines_agree &&
                !(options.strict && report.has_findings()) && !strict_undecided;
    return report;
}

} // namespace hrcplan::verify
