// The two model checkers side by side (issue 5): the core's explorer and SPIN on
// the exported model, K = 2, every scenario, on the casing model and the 42-task
// gearbox model. Counters: states, states per second, memory. SPIN's time is its
// safety search (pan), not building pan.c (reported as compile_s).
#include "lines.hpp"     // the L x S generator (tests/support/lines.hpp), shared with the tests
#include "por_bound.hpp" // what a partial-order reduction could save

#include <hrcplan/detail/graph.hpp>
#include <hrcplan/parse.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/spin.hpp>

#include <benchmark/benchmark.h>

#include <fstream>
#include <sstream>
#include <unordered_set>

namespace {

using namespace hrcplan;

Job load(const std::string& rel) {
    std::ifstream in(std::string(HRCPLAN_SOURCE_DIR) + "/" + rel);
    std::stringstream s;
    s << in.rdbuf();
    return *parse_job(s.str()).job;
}

void Explore(benchmark::State& state, const char* file) {
    Job job = load(file);
    auto space = scenario_space(job);
    std::size_t states = 0, memory = 0;
    double seconds = 0;
    for (auto _ : state) {
        states = memory = 0;
        seconds = 0;
        for (const auto& s : space) {
            auto r = verify::explore(job, s);
            states += r.states;
            memory = std::max(memory, r.memory_bytes);
            seconds += r.seconds;
        }
    }
    state.counters["states"] = static_cast<double>(states);
    state.counters["states_per_s"] = static_cast<double>(states) / seconds;
    state.counters["memory_MB"] = static_cast<double>(memory) / 1e6;
}

void Spin(benchmark::State& state, const char* file) {
    Job job = load(file);
    verify::SpinResult r;
    for (auto _ : state) {
        verify::SpinOptions o;
        o.liveness = false;
        r = verify::spin_verify(job, {}, o);
        state.SetIterationTime(r.seconds);
    }
    state.counters["states"] = static_cast<double>(r.states);
    state.counters["states_per_s"] = static_cast<double>(r.states) / r.seconds;
    state.counters["memory_MB"] = static_cast<double>(r.memory_bytes) / 1e6;
    state.counters["compile_s"] = r.compile_seconds;
    state.counters["holds"] = r.holds;
}

// Issue 12's jobs: L lines x S stations, every scenario, K = 2. `identical`: the
// two robots are interchangeable (both mandatory), so that symmetry applies.
struct Mode {
    bool symmetry = true, compact = false, identical = false;
    unsigned threads = 1;
    bool dead_tasks = false; ///< the dead-task reduction (off: the abstraction's own states)
};

void Stations(benchmark::State& state, int lines, int stations, Mode mode) {
    Job job = *parse_job(testing::lines_job(lines, stations, mode.identical)).job;
    auto space = scenario_space(job);
    verify::ExploreOptions o;
    o.symmetry = mode.symmetry;
    o.compact = mode.compact;
    o.threads = mode.threads;
    o.dead_tasks = mode.dead_tasks;
    std::size_t states = 0, stored = 0, memory = 0;
    double seconds = 0, omission = 0;
    bool complete = true;
    for (auto _ : state) {
        states = stored = memory = 0;
        seconds = omission = 0;
        for (const auto& s : space) {
            auto r = verify::explore(job, s, o);
            states += r.states;
            stored += r.stored_bytes;
            memory = std::max(memory, r.memory_bytes);
            seconds += r.seconds;
            omission += r.omission_probability;
            complete = complete && r.complete && !r.violation;
        }
    }
    state.counters["tasks"] = static_cast<double>(job.top_level_count());
    state.counters["states"] = static_cast<double>(states);
    state.counters["states_per_s"] = static_cast<double>(states) / seconds;
    state.counters["bytes_per_state"] = static_cast<double>(stored) / static_cast<double>(states);
    state.counters["peak_MB"] = static_cast<double>(memory) / 1e6;
    state.counters["holds"] = complete;
    if (mode.compact)
        state.counters["omission_p"] = omission;
}

BENCHMARK_CAPTURE(Stations, 2x3_exact, 2, 3, Mode{false, false, false, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 2x3_dead, 2, 3, Mode{false, false, false, 1, true})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 2x3_compact, 2, 3, Mode{false, true, false, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 2x3_2threads, 2, 3, Mode{false, false, false, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 2x3_identical_exact, 2, 3, Mode{false, false, true, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 2x3_identical_symmetry, 2, 3, Mode{true, false, true, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 3x2_exact, 3, 2, Mode{false, false, false, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 3x2_dead, 3, 2, Mode{false, false, false, 1, true})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
// minutes each: run with --benchmark_filter=3x3 (or 4x4)
BENCHMARK_CAPTURE(Stations, 3x3_exact, 3, 3, Mode{false, false, false, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 3x3_dead, 3, 3, Mode{false, false, false, 1, true})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 3x3_compact_2threads, 3, 3, Mode{false, true, false, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 3x3_dead_compact, 3, 3, Mode{false, true, false, 1, true})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 3x3_dead_2threads, 3, 3, Mode{false, false, false, 2, true})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 4x4_dead, 4, 4, Mode{false, false, false, 1, true})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 4x4_dead_2threads, 4, 4, Mode{false, false, false, 2, true})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 4x4_dead_compact_2threads, 4, 4, Mode{false, true, false, 2, true})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Stations, 4x4_compact_2threads, 4, 4, Mode{false, true, false, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

BENCHMARK_CAPTURE(Explore, casing, "models/casing-assembly.job")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Spin, casing, "models/casing-assembly.job")
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(Explore, gearbox, "models/gearbox-assembly.job")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(Spin, gearbox, "models/gearbox-assembly.job")
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(1);

// What any persistent-set (stubborn-set) reduction could save, measured rather than
// argued (tests/support/por_bound.hpp, docs/verification.md): every scenario, K = 2,
// the dead-task reduction's graph. irreducible: the share of states with two moves or
// more where every persistent set is every enabled move; skippable: the share of
// their moves outside the smallest persistent set allowed; quiet: the share of those
// states where only completions are enabled, and the same two figures for them.
void PorBoundOf(benchmark::State& state, const Job& job, bool static_relation) {
    verify::ExploreOptions o;
    o.dead_tasks = true;
    testing::PorBound total;
    for (auto _ : state) {
        total = testing::por_bound_job(job, o, 400000, static_relation);
    }
    state.counters["tasks"] = static_cast<double>(job.top_level_count());
    state.counters["states"] = static_cast<double>(total.states);
    state.counters["branching"] = static_cast<double>(total.branching);
    state.counters["irreducible"] =
        static_cast<double>(total.irreducible) / static_cast<double>(total.branching);
    state.counters["skippable"] =
        static_cast<double>(total.skippable) / static_cast<double>(total.moves);
    state.counters["commuting_pairs"] =
        static_cast<double>(total.commuting) / static_cast<double>(total.pairs);
    state.counters["quiet"] =
        static_cast<double>(total.quiet) / static_cast<double>(total.branching);
    state.counters["quiet_irreducible"] =
        static_cast<double>(total.quiet_irreducible) / static_cast<double>(total.quiet);
    state.counters["quiet_skippable"] =
        static_cast<double>(total.quiet_skippable) / static_cast<double>(total.quiet_moves);
    state.counters["complete"] = total.complete && !total.violated;
}
void PorBoundLines(benchmark::State& state, int lines, int stations, bool dedicated,
                   bool static_relation) {
    PorBoundOf(state,
               *parse_job(dedicated ? testing::dedicated_lines_job(lines, stations)
                                    : testing::lines_job(lines, stations))
                    .job,
               static_relation);
}
void PorBoundModel(benchmark::State& state, const char* file, bool static_relation) {
    PorBoundOf(state, load(file), static_relation);
}
BENCHMARK_CAPTURE(PorBoundLines, shared_2x2, 2, 2, false, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundLines, shared_2x2_static, 2, 2, false, true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundLines, shared_2x3, 2, 3, false, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundLines, shared_2x3_static, 2, 3, false, true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundLines, shared_3x2, 3, 2, false, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundLines, shared_3x2_static, 3, 2, false, true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundLines, dedicated_2x2, 2, 2, true, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundLines, dedicated_2x2_static, 2, 2, true, true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundLines, dedicated_3x2, 3, 2, true, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundLines, dedicated_3x2_static, 3, 2, true, true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundModel, casing, "models/casing-assembly.job", false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundModel, casing_static, "models/casing-assembly.job", true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundModel, gearbox, "models/gearbox-assembly.job", false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(PorBoundModel, gearbox_static, "models/gearbox-assembly.job", true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

} // namespace

BENCHMARK_MAIN();
// What a State kept in a BFS level costs on a 66-task job: the first 300,000 states of
// one scenario kept at once, their memory counted once per shared part (State::
// memory_bytes), and how many distinct adapted graphs they hold (detail::shared_graph).
void FrontierBytes(benchmark::State& state, int lines, int stations) {
    Job job = *parse_job(testing::lines_job(lines, stations, false)).job;
    auto space = scenario_space(job);
    for (auto _ : state) {
        std::vector<State> kept;
        verify::ExploreOptions o;
        o.max_states = 300000;
        o.visit = [&](const State& s) { kept.push_back(s); };
        (void)verify::explore(job, space[0], o);
        std::unordered_set<const void*> seen;
        std::size_t total = 0, graphs = 0;
        std::unordered_set<const void*> gs;
        for (const auto& s : kept) {
            total += s.memory_bytes(seen);
            gs.insert(&hrcplan::detail::graph_of(s));
        }
        state.counters["states"] = double(kept.size());
        state.counters["bytes_per_state"] = double(total) / double(kept.size());
        state.counters["graphs"] = double(gs.size());
        std::unordered_set<const void*> one;
        state.counters["graph_bytes"] = double(kept.back().memory_bytes(one));
    }
}
BENCHMARK_CAPTURE(FrontierBytes, 4x4, 4, 4)->Iterations(1)->Unit(benchmark::kMillisecond);
