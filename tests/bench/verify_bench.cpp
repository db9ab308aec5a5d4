// The two model checkers side by side (issue 5): the core's explorer and SPIN on
// the exported model, K = 2, every scenario, on the casing model and the 42-task
// gearbox model. Counters: states, states per second, memory. SPIN's time is its
// safety search (pan), not building pan.c (reported as compile_s).
#include <hrcplan/parse.hpp>
#include <hrcplan/verify/explore.hpp>
#include <hrcplan/verify/spin.hpp>

#include <benchmark/benchmark.h>

#include <fstream>
#include <sstream>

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

BENCHMARK_CAPTURE(Explore, casing, "models/casing-assembly.job")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Spin, casing, "models/casing-assembly.job")->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1);
BENCHMARK_CAPTURE(Explore, gearbox, "models/gearbox-assembly.job")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(Spin, gearbox, "models/gearbox-assembly.job")->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1);

} // namespace

BENCHMARK_MAIN();
