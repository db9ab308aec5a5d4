// The Z3 encoding's cost (issue 4): every scenario of the casing model as
// `hrcplan check` runs it, the optimal schedule of the gearbox model, and
// generated jobs of 10 to 300 tasks with 2 humans and 2 robots, optimal and
// feasible. Each row's counters say whether Z3 answered and what it found; the
// reference in the same run is the fixpoint feasibility check of the same job.
// Issue 12: all of `check` on the stations job (tests/support/stations.hpp) of
// 101 to 10,001 tasks, against the fixpoint over its 4 scenarios, and the timed
// encoding `check` used to ask (z3_schedule) on the small ones.
#include "stations.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/checks.hpp>
#include <hrcplan/verify/z3_schedule.hpp>

#include <benchmark/benchmark.h>

#include <fstream>
#include <random>
#include <sstream>

namespace {

using namespace hrcplan;

Job load(const std::string& rel) {
    std::ifstream in(std::string(HRCPLAN_SOURCE_DIR) + "/" + rel);
    std::stringstream s;
    s << in.rdbuf();
    auto r = parse_job(s.str());
    if (!r.job)
        throw std::runtime_error("cannot load " + rel);
    return *r.job;
}

// A random AND/OR job: tasks in layers of about four; each names one or two
// tasks of the previous layers, `&` or `|`; a quarter go to either human, a
// quarter to either robot, the rest to a named actor; human tasks at level 1 or
// 2; durations 1 to 5. The last task is final and needs the last layer.
Job generated(int n, unsigned seed) {
    std::mt19937 rng(seed);
    auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
    std::ostringstream s;
    s << "job \"gen" << n << "\"\nactor H1 human levels 1..2\nactor H2 human levels 1..2\n"
      << "actor R1 robot\nactor R2 robot\n";
    const char* who[] = {"any human", "any robot", "H1", "H2", "R1", "R2"};
    for (int i = 1; i < n; ++i) {
        int w = pick(0, 5);
        s << "task T" << i << " \"t\" by " << who[w];
        if (i > 1) {
            int lo = std::max(1, i - 8);
            int a = pick(lo, i - 1), b = pick(lo, i - 1);
            s << " after T" << a;
            if (b != a)
                s << (pick(0, 1) ? " & T" : " | T") << b;
        }
        bool human = w == 0 || w == 2 || w == 3;
        if (human && pick(0, 3) == 0)
            s << " level 2";
        s << " duration " << pick(1, 5) << "\n";
    }
    s << "task T" << n << " \"done\" by any human after T" << n - 1;
    if (n > 3)
        s << " & T" << n - 2;
    s << " final\n";
    auto r = parse_job(s.str());
    if (!r.job)
        throw std::runtime_error("generated job does not build");
    return *r.job;
}

void report(benchmark::State& state, const verify::ScheduleResult& r) {
    state.counters["feasible"] = r.feasible;
    state.counters["optimal"] = r.proven_optimal;
    state.counters["timed_out"] = r.timed_out;
    state.counters["makespan"] = r.makespan;
}

void CasingEveryScenarioZ3(benchmark::State& state) {
    Job job = load("models/casing-assembly.job");
    for (auto _ : state) {
        auto v = verify::scenario_verdicts(job);
        benchmark::DoNotOptimize(v);
        state.counters["scenarios"] = static_cast<double>(v.size());
    }
}
BENCHMARK(CasingEveryScenarioZ3)->Unit(benchmark::kMillisecond);

void CasingEveryScenarioFixpoint(benchmark::State& state) { // the reference
    Job job = load("models/casing-assembly.job");
    auto space = scenario_space(job);
    for (auto _ : state)
        for (const auto& s : space)
            benchmark::DoNotOptimize(verify::feasible(job, s));
}
BENCHMARK(CasingEveryScenarioFixpoint)->Unit(benchmark::kMillisecond);

void CasingCheckJob(benchmark::State& state) { // all of hrcplan check's static checks
    Job job = load("models/casing-assembly.job");
    for (auto _ : state)
        benchmark::DoNotOptimize(verify::check_job(job));
}
BENCHMARK(CasingCheckJob)->Unit(benchmark::kMillisecond);

void ModelOptimal(benchmark::State& state, const char* file) {
    Job job = load(file);
    Scenario s = full_scenario(job);
    auto online = simulate(job, s, {});
    verify::ScheduleOptions o;
    o.optimal = true;
    o.upper_bound = online.value().summary.makespan;
    for (auto _ : state) {
        auto r = verify::z3_schedule(job, s, o);
        report(state, r);
    }
    state.counters["online_makespan"] = online.value().summary.makespan;
}
BENCHMARK_CAPTURE(ModelOptimal, casing, "models/casing-assembly.job")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(ModelOptimal, gearbox_42_tasks, "models/gearbox-assembly.job")
    ->Unit(benchmark::kMillisecond);

// state.range(0) tasks, range(1): 1 = optimal with the online makespan as upper
// bound, 0 = feasible; seeds fixed so that every run measures the same jobs
void Generated(benchmark::State& state) {
    const int n = static_cast<int>(state.range(0));
    const bool optimal = state.range(1) != 0;
    Job job = generated(n, 7u + static_cast<unsigned>(n));
    Scenario s = full_scenario(job);
    verify::ScheduleOptions o;
    o.optimal = optimal;
    o.timeout_ms = 60000;
    auto online = simulate(job, s, {});
    if (optimal && online.ok() && online.value().summary.finished)
        o.upper_bound = online.value().summary.makespan;
    for (auto _ : state) {
        auto r = verify::z3_schedule(job, s, o);
        report(state, r);
    }
    if (online.ok())
        state.counters["online_makespan"] = online.value().summary.makespan;
}
BENCHMARK(Generated)
    ->ArgsProduct({{10, 30, 100, 300}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

void GeneratedFixpoint(benchmark::State& state) { // the reference: the linear check
    Job job =
        generated(static_cast<int>(state.range(0)), 7u + static_cast<unsigned>(state.range(0)));
    Scenario s = full_scenario(job);
    for (auto _ : state)
        benchmark::DoNotOptimize(verify::feasible(job, s));
}
BENCHMARK(GeneratedFixpoint)->Arg(10)->Arg(30)->Arg(100)->Arg(300)->Unit(benchmark::kMicrosecond);

Job stations(int tasks) {
    auto r = parse_job(testing::stations_job(tasks / 4));
    if (!r.job)
        throw std::runtime_error("the stations job does not build");
    return *r.job;
}

// what `hrcplan check` runs: relevance (up to 2000 tasks), Z3's Boolean
// question per scenario, the fixpoint, recovery
void StationsCheck(benchmark::State& state) {
    Job job = stations(static_cast<int>(state.range(0)));
    for (auto _ : state) {
        auto d = verify::check_job(job);
        state.counters["diagnostics"] = static_cast<double>(d.size());
        benchmark::DoNotOptimize(d);
    }
    state.counters["tasks"] = static_cast<double>(job.top_level_count());
}
BENCHMARK(StationsCheck)
    ->Arg(100)
    ->Arg(500)
    ->Arg(2000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// Z3 alone: every scenario, one encoding, each decided (counter undecided = 0)
void StationsScenarioVerdicts(benchmark::State& state) {
    Job job = stations(static_cast<int>(state.range(0)));
    for (auto _ : state) {
        auto v = verify::scenario_verdicts(job);
        double undecided = 0, disagree = 0;
        for (const auto& x : v) {
            undecided += x.timed_out;
            disagree += !x.timed_out && x.z3 != x.fixpoint;
        }
        state.counters["undecided"] = undecided;
        state.counters["disagree"] = disagree;
    }
}
BENCHMARK(StationsScenarioVerdicts)
    ->Arg(100)
    ->Arg(500)
    ->Arg(2000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

void StationsFixpoint(benchmark::State& state) { // the reference: every scenario by the fixpoint
    Job job = stations(static_cast<int>(state.range(0)));
    auto space = scenario_space(job);
    for (auto _ : state)
        for (const auto& s : space)
            benchmark::DoNotOptimize(verify::feasible(job, s));
}
BENCHMARK(StationsFixpoint)
    ->Arg(100)
    ->Arg(500)
    ->Arg(2000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond);

// what `check` asked before issue 12: the timed encoding, every scenario (10 s each at most)
void StationsTimed(benchmark::State& state) {
    Job job = stations(static_cast<int>(state.range(0)));
    verify::ScheduleOptions o;
    o.timeout_ms = 10000;
    for (auto _ : state) {
        double undecided = 0;
        for (const auto& s : scenario_space(job))
            undecided += verify::z3_schedule(job, s, o).timed_out;
        state.counters["undecided"] = undecided;
    }
}
BENCHMARK(StationsTimed)->Arg(40)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);

} // namespace

BENCHMARK_MAIN();
