// The runtime driver behind `hrcplan run`: the pure core, a journal, and the
// line protocol, independent of where the lines come from (standard input, or
// the MQTT bridge). One JSON object in; zero or more JSON objects out, through a
// sink, in the order they happen.
#pragma once

#include "cli/scenario_options.hpp"

#include <hrcplan/scheduler.hpp>

#include <nlohmann/json.hpp>

#include <functional>
#include <iosfwd>
#include <optional>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>

namespace hrcplan::cli {

/// Where output lines go. Called once per line, in order.
using Sink = std::function<void(const nlohmann::json&)>;

/// A monitor event from one JSON object, or why not. Every value must fit its
/// type exactly (no narrowing, no defaults), and a field the event does not have
/// is an error. An optional "id" (string or integer) names the event for
/// duplicate suppression.
Result<Event> parse_event(const nlohmann::json& j);

/// The longest input line (or MQTT message) the driver takes: 1 MiB.
inline constexpr std::size_t max_line_bytes = std::size_t{1} << 20;
nlohmann::json to_json(const Event& e);

/// What a transition (an observed event, then schedule()) brought: the recovery
/// copies it inserted and the tasks it discarded, in node order. `observed` is
/// the discard candidates of the event's transition (observe_effects); `first`:
/// everything in `after` is new (the start of a run).
struct Changes {
    std::vector<NodeId> recovery, discarded;
};
Changes changes(const State& before, const std::vector<NodeId>& observed, const Scheduled& after,
                bool first);

struct DriverOptions {
    std::string file;
    ScenarioOptions scenario;
    std::string journal_path;
    bool resume = false;
    int max_failures = 16;
};

class Driver {
public:
    explicit Driver(Sink sink) : sink_(std::move(sink)) {}

    /// Loads the job, rebuilds the state from the journal on --resume, opens the
    /// journal, and emits the first lines. Returns an exit code; `ok` when the
    /// driver is ready for input. Diagnostics go to `err`.
    int open(const DriverOptions& options, std::ostream& err);

    /// One input line (its number for error lines). Returns false when the run
    /// cannot go on (the journal cannot be written: exit 2).
    bool feed(std::string_view line, std::size_t number);
    /// Reports line `number` as longer than max_line_bytes (the reader drops it).
    void too_long(std::size_t number);

    [[nodiscard]] bool finished() const;
    [[nodiscard]] const Job& job() const { return *job_; }
    [[nodiscard]] const State& state() const { return cur_->state; }
    /// events accepted so far, journal included
    [[nodiscard]] std::size_t accepted() const { return accepted_; }

private:
    void emit(const nlohmann::json& j) { sink_(j); }
    /// `observed`: the state observe() returned (its discard candidates and
    /// abandonments), none at the start of a run.
    void report(const State& before, const Observed* observed, const Scheduled& after, bool first);

    Sink sink_;
    std::optional<Job> job_;
    std::optional<Scheduled> cur_;
    int journal_fd_ = -1;
    std::map<std::string, std::string> ids_; ///< ids of accepted events (as JSON) -> the event (as JSON)
    std::uint32_t last_crc_ = 0;             ///< of the journal's last line
    std::size_t accepted_ = 0;

public:
    Driver(const Driver&) = delete;
    Driver& operator=(const Driver&) = delete;
    ~Driver();
};

/// The MQTT bridge: `hrcplan run FILE --mqtt HOST:PORT`. Defined in mqtt.cpp.
struct MqttOptions {
    std::string host = "127.0.0.1";
    int port = 1883;
    std::string prefix;        ///< default hrcplan/JOB
    std::string client_id;     ///< default hrcplan-JOB
    double connect_timeout = 30; ///< seconds to wait for the broker at start
    bool stay = false;         ///< keep serving after the job is finished
};
int run_mqtt(const DriverOptions& options, const MqttOptions& mqtt, std::ostream& out, std::ostream& err);

} // namespace hrcplan::cli
