// Parse + check of generated jobs of 1,000 to 100,000 tasks: chains of stations,
// each with a robot, a novice and an expert alternative (tests/support/stations.hpp). The reference
// in the same run is nlohmann::json parsing the same job written as JSON: a widely used, well-tuned
// parser of a simpler language, so the ratio says how our X3 grammar (with positions, comments and
// validation) compares.
#include "stations.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/verify/checks.hpp>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include <map>

namespace {

std::string job_text(int tasks) {
    return hrcplan::testing::stations_job(tasks / 4);
}

std::string job_json(int tasks) {
    nlohmann::json j;
    j["job"] = "stations";
    j["actors"] = {{{"name", "H"}, {"kind", "human"}, {"levels", {1, 2}}},
                   {{"name", "R"}, {"kind", "robot"}, {"optional", true}}};
    auto& ts = j["tasks"];
    ts.push_back({{"id", "S0"}, {"description", "Start the job"}, {"by", "H"}});
    int stations = tasks / 4;
    for (int k = 1; k <= stations; ++k) {
        std::string p = "S" + std::to_string(k - 1), n = std::to_string(k);
        ts.push_back({{"id", "R" + n},
                      {"description", "Station " + n + ", robot"},
                      {"by", "R"},
                      {"after", p},
                      {"duration", 2},
                      {"uses", {"cell" + n}}});
        ts.push_back({{"id", "N" + n},
                      {"description", "Station " + n + ", step by step"},
                      {"by", "H"},
                      {"after", p},
                      {"duration", 4}});
        ts.push_back({{"id", "E" + n},
                      {"description", "Station " + n + ", expert"},
                      {"by", "H"},
                      {"after", p},
                      {"level", 2},
                      {"duration", 3}});
        ts.push_back({{"id", "S" + n},
                      {"description", "Check station " + n},
                      {"by", "any human"},
                      {"after", {"|", "R" + n, "N" + n, "E" + n}}});
    }
    return j.dump(1);
}

const std::string& cached_text(int n) {
    static std::map<int, std::string> cache;
    auto [it, fresh] = cache.try_emplace(n);
    if (fresh)
        it->second = job_text(n);
    return it->second;
}

void BM_Parse(benchmark::State& state) {
    const std::string& text = cached_text(static_cast<int>(state.range(0)));
    std::size_t bytes_per_task = 0;
    for (auto _ : state) {
        auto r = hrcplan::parse_job(text);
        if (!r.job)
            state.SkipWithError("parse failed");
        else
            bytes_per_task = r.job->memory_bytes() / r.job->top_level_count();
        benchmark::DoNotOptimize(r);
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
    state.counters["job_bytes_per_task"] = static_cast<double>(bytes_per_task);
    state.counters["text_MB"] = static_cast<double>(text.size()) / 1e6;
}

void BM_Check(benchmark::State& state) {
    auto r = hrcplan::parse_job(cached_text(static_cast<int>(state.range(0))));
    if (!r.job) {
        state.SkipWithError("parse failed");
        return;
    }
    for (auto _ : state) {
        auto d = hrcplan::verify::check_job(*r.job);
        if (d.has_errors())
            state.SkipWithError("unexpected errors");
        benchmark::DoNotOptimize(d);
    }
    state.SetItemsProcessed(
        static_cast<std::int64_t>(state.iterations() * r.job->top_level_count()));
}

void BM_ReferenceJsonParse(benchmark::State& state) {
    std::string text = job_json(static_cast<int>(state.range(0)));
    for (auto _ : state) {
        auto j = nlohmann::json::parse(text);
        benchmark::DoNotOptimize(j);
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
}

} // namespace

BENCHMARK(BM_Parse)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReferenceJsonParse)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Check)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
