// Complete simulated runs of generated jobs of 1,000 to 100,000 tasks: chains of
// stations, each with a robot, a novice (level 1) and an expert (level 2)
// alternative and a check by any human. The reference in the same run is a
// faithful implementation of the paper's Algorithm 1: every pass scans every task,
// checkLevel and discardEqTasks recompute the equivalent tasks from the graph on
// every call. Both runs are discrete-event with the tasks' durations; the counter
// `events_per_second` counts starts and completions.
#include <hrcplan/parse.hpp>
#include <hrcplan/scheduler.hpp>
#include <hrcplan/simulate.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <queue>

namespace {

using namespace hrcplan;

std::string stations(int tasks, bool robot_first) {
    std::string s = "job \"stations\"\nactor H human levels 1..2\nactor R robot optional\n";
    s += "task S0 \"Start\" by H\n";
    int n = tasks / 4;
    for (int k = 1; k <= n; ++k) {
        std::string p = "S" + std::to_string(k - 1), i = std::to_string(k);
        std::string robot = "task R" + i + " \"robot " + i + "\" by R after " + p +
                            " duration 2 uses cell" + i + "\n";
        if (robot_first)
            s += robot;
        s += "task N" + i + " \"novice " + i + "\" by H after " + p + " duration 4\n";
        s += "task E" + i + " \"expert " + i + "\" by H after " + p + " level 2 duration 3\n";
        if (!robot_first)
            s += robot;
        s += "task S" + i + " \"check " + i + "\" by any human after R" + i + " | N" + i + " | E" +
             i + (k == n ? " final" : "") + "\n";
    }
    return s;
}

const Job& job_of(int tasks) {
    static std::map<int, Job> cache;
    auto it = cache.find(tasks);
    if (it == cache.end())
        it = cache.emplace(tasks, *parse_job(stations(tasks, false)).job).first;
    return it->second;
}

// ------------------------------------------------------------ the core

struct CoreRun {
    std::size_t events = 0;
    double makespan = 0;
    std::vector<State> states;
};

CoreRun run_core(const Job& job, bool keep_states) {
    CoreRun out;
    State s = start(job, full_scenario(job)).value();
    using Item = std::tuple<double, std::uint64_t, NodeId>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> running;
    std::uint64_t seq = 0;
    double now = 0;
    for (;;) {
        Scheduled sched = schedule(s);
        s = std::move(sched.state);
        if (keep_states)
            out.states.push_back(s);
        for (const Assignment& a : sched.assignments) {
            running.emplace(now + job.duration(origin(s, a.task)), seq++, a.task);
            ++out.events;
        }
        if (finished(s) || running.empty())
            break;
        auto [t, q, x] = running.top();
        running.pop();
        now = t;
        s = observe(s, Succeeded{std::string(node_name(s, x))}).value();
        if (keep_states)
            out.states.push_back(s);
        ++out.events;
    }
    out.makespan = now;
    return out;
}

// ------------------------------------------------- the paper's Algorithm 1

class PaperScheduler {
  public:
    explicit PaperScheduler(const Job& job) : job_(job), n_(job.top_level_count()) {
        discarded_.assign(n_, false);
        done_.assign(n_, false);
        running_.assign(n_, false);
        busy_.assign(job.actor_count(), false);
        level_ = job.actor(*job.find_actor("H")).max_level;
    }

    // One pass of lines 8-16 over every task; returns the (task, actor) started.
    std::vector<std::pair<TaskId, ActorId>> pass() {
        std::vector<std::pair<TaskId, ActorId>> started;
        for (TaskId t = 0; t < n_; ++t) {
            if (discarded_[t] || done_[t] || running_[t])
                continue;
            auto actor = check_requirements(t);
            if (!actor || !check_level(t))
                continue;
            busy_[*actor] = true;
            running_[t] = true;
            started.emplace_back(t, *actor);
            for (TaskId e : equivalent_tasks(t)) // discardEqTasks
                discarded_[e] = true;
        }
        return started;
    }

    void finish(TaskId t, ActorId a) {
        running_[t] = false;
        done_[t] = true;
        busy_[a] = false;
    }

    bool done(TaskId t) const { return done_[t]; }

  private:
    std::optional<ActorId> check_requirements(TaskId t) const {
        if (!evaluate(job_.precedence(t), [&](TaskId u) { return bool(done_[u]); }))
            return std::nullopt;
        Scenario all = full_scenario(job_);
        for (ActorId a = 0; a < job_.actor_count(); ++a)
            if (!busy_[a] && can_take(job_, t, a, all))
                return a;
        return std::nullopt;
    }

    bool check_level(TaskId t) const { // Algorithm 2
        if (!job_.is_human_task(t))
            return true;
        for (TaskId e : equivalent_tasks(t))
            if (job_.level(e) > job_.level(t) && job_.level(e) <= level_)
                return false;
        return job_.level(t) <= level_;
    }

    // getEqTasks(T, G), recomputed from the graph on every call: for every OR
    // node of the graph, the first tasks of the alternatives other than the one T
    // starts (the paper's "first tasks of equivalent paths").
    std::vector<TaskId> equivalent_tasks(TaskId t) const {
        std::vector<TaskId> out;
        for (TaskId d = 0; d < n_; ++d) {
            FormulaView f = job_.precedence(d);
            if (f.kind() != FormulaView::Kind::any)
                continue;
            bool mine = false;
            for (FormulaView op : f)
                mine = mine || (op.is_ref() && op.task() == t);
            if (!mine)
                continue;
            for (FormulaView op : f)
                for_each_ref(op, [&](TaskId u) {
                    if (u != t)
                        out.push_back(u);
                });
        }
        return out;
    }

    const Job& job_;
    std::size_t n_;
    std::vector<bool> discarded_, done_, running_, busy_;
    int level_ = 1;
};

std::size_t run_paper(const Job& job) {
    PaperScheduler p(job);
    using Item = std::tuple<double, std::uint64_t, TaskId, ActorId>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> running;
    std::uint64_t seq = 0;
    std::size_t events = 0;
    double now = 0;
    while (!p.done(job.final_task())) { // line 7
        for (auto [t, a] : p.pass()) {
            running.emplace(now + job.duration(t), seq++, t, a);
            ++events;
        }
        if (running.empty())
            break;
        auto [time, q, t, a] = running.top();
        running.pop();
        now = time;
        p.finish(t, a);
        ++events;
    }
    return events;
}

// events per second, and the cost of one event in microseconds (the `s` that
// Google Benchmark appends to an inverted rate reads as "us" here).
void event_counters(benchmark::State& state, std::size_t events) {
    state.counters["events"] = static_cast<double>(events);
    state.counters["events_per_second"] = benchmark::Counter(
        static_cast<double>(events), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["us_per_event"] = benchmark::Counter(
        static_cast<double>(events) * 1e-6,
        benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_CoreRun(benchmark::State& state) {
    const Job& job = job_of(static_cast<int>(state.range(0)));
    std::size_t events = 0;
    for (auto _ : state) {
        CoreRun r = run_core(job, false);
        events = r.events;
        benchmark::DoNotOptimize(r);
    }
    event_counters(state, events);
}

void BM_PaperAlgorithm1Run(benchmark::State& state) {
    const Job& job = job_of(static_cast<int>(state.range(0)));
    std::size_t events = 0;
    for (auto _ : state)
        benchmark::DoNotOptimize(events = run_paper(job));
    event_counters(state, events);
}

// Keeping every intermediate state of a run: bytes of all states together against
// one state alone (the last one, counted by itself).
void BM_KeepEveryState(benchmark::State& state) {
    const Job& job = job_of(static_cast<int>(state.range(0)));
    double ratio = 0, all_bytes = 0, one_bytes = 0, states = 0;
    for (auto _ : state) {
        CoreRun r = run_core(job, true);
        std::unordered_set<const void*> seen_all, seen_one;
        std::size_t all = 0;
        for (const State& s : r.states)
            all += s.memory_bytes(seen_all);
        std::size_t one = r.states.back().memory_bytes(seen_one);
        ratio = static_cast<double>(all) / static_cast<double>(one);
        all_bytes = static_cast<double>(all);
        one_bytes = static_cast<double>(one);
        states = static_cast<double>(r.states.size());
    }
    state.counters["states"] = states;
    state.counters["all_states_MB"] = all_bytes / 1e6;
    state.counters["one_state_MB"] = one_bytes / 1e6;
    state.counters["all_over_one"] = ratio;
}

// Issue 25: `simulate` against the core's own run (what `run` does per event) on
// the same job: a chain and a star of n tasks. The simulator reports what each
// event changed from the core's effects, not by scanning every task, so its cost
// per event stays near the core's (target: within 3x at 100k tasks).
const Job& shape_of(int tasks, bool star) {
    static std::map<std::pair<int, bool>, Job> cache;
    auto key = std::pair(tasks, star);
    auto it = cache.find(key);
    if (it == cache.end()) {
        std::string s = "job \"shape\"\nactor H human\nactor R robot\n";
        for (int i = 0; i < tasks; ++i)
            s += "task T" + std::to_string(i) + " \"t\" by " + (i % 2 ? "H" : "R") +
                 (star || i == 0 ? std::string() : " after T" + std::to_string(i - 1)) + "\n";
        s += "task F \"f\" by H after ";
        if (star)
            for (int i = 0; i < tasks; ++i)
                s += (i ? " & T" : "T") + std::to_string(i);
        else
            s += "T" + std::to_string(tasks - 1);
        s += " final\n";
        it = cache.emplace(key, *parse_job(s).job).first;
    }
    return it->second;
}

void BM_ShapeCore(benchmark::State& state) {
    const Job& job = shape_of(static_cast<int>(state.range(0)), state.range(1) != 0);
    std::size_t events = 0;
    for (auto _ : state) {
        CoreRun r = run_core(job, false);
        events = r.events;
        benchmark::DoNotOptimize(r);
    }
    event_counters(state, events);
}

void BM_ShapeSimulate(benchmark::State& state) {
    const Job& job = shape_of(static_cast<int>(state.range(0)), state.range(1) != 0);
    std::size_t events = 0;
    for (auto _ : state) {
        auto r = simulate(job, full_scenario(job), {});
        events = static_cast<std::size_t>(
            std::count_if(r.value().events.begin(), r.value().events.end(), [](const auto& e) {
                return e.kind == "start" || e.kind == "succeeded";
            })); // as the core's run counts them
        benchmark::DoNotOptimize(r);
    }
    event_counters(state, events);
}

} // namespace

// the star only at 10k: the core's own completions are quadratic there (each one
// evaluates F's formula of n operands), 250 s at 100k, and so is `run`
BENCHMARK(BM_ShapeCore)
    ->Args({10000, 0})
    ->Args({100000, 0})
    ->Args({10000, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_ShapeSimulate)
    ->Args({10000, 0})
    ->Args({100000, 0})
    ->Args({10000, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_CoreRun)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperAlgorithm1Run)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KeepEveryState)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_MAIN();
