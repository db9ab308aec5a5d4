// The fuzz targets' bodies, shared by the libFuzzer entry points (fuzz_*.cpp,
// built by tools/fuzz.sh with clang) and by the unit test that runs the seed
// corpus and every kept crash input (tests/unit/fuzz_corpus_test.cpp). A broken
// property throws PropertyBroken: libFuzzer reports it as a crash, the unit test
// as a failure.
#pragma once

#include "cli/trace.hpp"

#include <hrcplan/parse.hpp>
#include <hrcplan/print.hpp>
#include <hrcplan/runtime/digest.hpp>
#include <hrcplan/runtime/journal.hpp>
#include <hrcplan/runtime/json.hpp>
#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/replay.hpp>

#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hrcplan::fuzz {

struct PropertyBroken : std::logic_error {
    using std::logic_error::logic_error;
};

inline void require(bool holds, const std::string& what) {
    if (!holds)
        throw PropertyBroken(what);
}

inline std::string read_all(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// The job the event, journal and trace targets run against: the casing model
/// (15 tasks, a restore and a correct path, an optional robot).
inline const std::string& casing_text() {
    static const std::string text =
        read_all(std::string(HRCPLAN_SOURCE_DIR) + "/models/casing-assembly.job");
    return text;
}
inline const Job& casing_job() {
    static const Job job = *parse_job(casing_text()).job;
    return job;
}

template <class F> void for_each_line(std::string_view data, F&& f) {
    for (std::size_t at = 0; at <= data.size();) {
        std::size_t nl = data.find('\n', at);
        if (nl == std::string_view::npos)
            nl = data.size();
        f(data.substr(at, nl - at));
        at = nl + 1;
    }
}

/// The job parser: whatever parses prints, and the printed text parses to a job
/// that prints the same.
inline void parse_print(std::string_view data) {
    auto first = parse_job(data);
    if (!first.job)
        return;
    const std::string printed = print(*first.job);
    auto second = parse_job(printed);
    require(second.job.has_value(), "the printed text does not parse:\n" + printed.substr(0, 2000));
    require(print(*second.job) == printed,
            "print(parse(print(job))) differs from print(job):\n" + printed.substr(0, 2000));
}

/// The event codec and the core: one event a line. A parsed event round-trips
/// through to_json; observe never crashes, and an event it refuses leaves the
/// state equal.
inline void events(std::string_view data) {
    const Job& job = casing_job();
    State s = schedule(start(job, full_scenario(job)).value()).state;
    for_each_line(data, [&](std::string_view line) {
        auto j = runtime::parse_json(line);
        if (j.is_discarded())
            return;
        auto e = runtime::parse_event(j);
        if (!e.ok())
            return;
        const nlohmann::json canonical = runtime::to_json(e.value());
        auto again = runtime::parse_event(canonical);
        require(again.ok() && runtime::to_json(again.value()) == canonical,
                "to_json does not round-trip: " + std::string(line.substr(0, 200)));
        const State before = s;
        auto next = observe(s, e.value());
        if (!next.ok()) {
            require(s == before, "a refused event changed the state");
            return;
        }
        s = schedule(next.value()).state;
    });
}

inline void replay_journal(const runtime::JournalRead& r, std::string_view data) {
    const Job& job = casing_job();
    if (!r.error.empty()) {
        require(r.error_line >= 1, "an error without a line");
        return;
    }
    require(r.keep <= data.size(), "keeps more than it read");
    if (r.fresh)
        return;
    auto st = start(job, r.scenario, StartOptions{r.max_failures});
    require(st.ok(),
            "a header the reader takes does not start: " + (st.ok() ? "" : st.error().message));
    State s = schedule(st.value()).state;
    for (const auto& entry : r.entries) {
        auto next = observe(s, entry.event);
        if (!next.ok())
            return;
        s = schedule(next.value()).state;
    }
}

/// The journal reader: on the bytes as they are (checksums mostly fail), and on
/// the same lines given valid checksums (so that the header's and the events'
/// validation is reached). What it accepts starts and replays without a crash.
inline void journal(std::string_view data) {
    const Job& job = casing_job();
    static const std::string sha = runtime::sha256_hex(casing_text());
    replay_journal(runtime::read_journal(job, sha, data), data);
    std::string sealed;
    std::uint32_t crc = 0;
    for_each_line(data, [&](std::string_view line) {
        if (line.size() < 2 || line.front() != '{' || line.back() != '}')
            return;
        std::uint32_t next = 0;
        sealed += runtime::journal_line(line, crc, next) + "\n";
        crc = next;
    });
    replay_journal(runtime::read_journal(job, sha, sealed), sealed);
}

/// replay's trace reader: what it accepts, the core's checker judges.
inline void trace(std::string_view data) {
    const Job& job = casing_job();
    auto r = cli::read_trace(job, std::string(data));
    if (r.diagnostics.has_errors())
        return;
    static_cast<void>(verify::check_trace(job, r.scenario.value_or(full_scenario(job)), r.entries));
}

} // namespace hrcplan::fuzz
