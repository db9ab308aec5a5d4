// The shell of `hrcplan run` over hrcplan::runtime's Cell: the line protocol,
// independent of where the lines come from (standard input, or the MQTT bridge).
// One JSON object in (decoded by hrcplan/runtime/json.hpp); zero or more JSON
// objects out, through a sink, in the order they happen. The journal, resume,
// duplicate ids and the outputs are the library's (hrcplan/runtime/cell.hpp).
#pragma once

#include "cli/scenario_options.hpp"

#include <hrcplan/runtime/cell.hpp>
#include <hrcplan/runtime/json.hpp>
#include <hrcplan/scheduler.hpp>

#include <nlohmann/json.hpp>

#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>

namespace hrcplan::cli {

// the codec and the transition's changes, under the names the command line had
using runtime::parse_event;
using runtime::to_json;

/// Where output lines go. Called once per line, in order.
using Sink = std::function<void(const nlohmann::json&)>;

/// The longest input line (or MQTT message) the driver takes: 1 MiB.
inline constexpr std::size_t max_line_bytes = std::size_t{1} << 20;

struct DriverOptions {
    std::string file;
    ScenarioOptions scenario;
    std::string journal_path;
    bool resume = false;
    int max_failures = 16;
    /// --max-failures was given: on --resume it must be the journal's bound
    bool max_failures_given = false;
};

class Driver {
  public:
    explicit Driver(Sink sink) : sink_(std::move(sink)) {}

    /// Loads the job, opens the journal (rebuilding the state from it on
    /// --resume), and emits the first lines. Returns an exit code; `ok` when the
    /// driver is ready for input. Diagnostics go to `err`.
    int open(const DriverOptions& options, std::ostream& err);

    /// One input line (its number for error lines). Returns false when the run
    /// cannot go on (the journal cannot be written: exit 2).
    bool feed(std::string_view line, std::size_t number);
    /// Reports line `number` as longer than max_line_bytes (the reader drops it).
    void too_long(std::size_t number);

    [[nodiscard]] bool finished() const;
    [[nodiscard]] const Job& job() const { return cell_->job(); }
    [[nodiscard]] const State& state() const { return cell_->state(); }
    /// events accepted so far, journal included
    [[nodiscard]] std::size_t accepted() const { return cell_->accepted(); }

  private:
    void emit(const nlohmann::json& j) { sink_(j); }

    Sink sink_;
    std::optional<runtime::Cell> cell_;
    std::ostream* err_ = nullptr; ///< open()'s: a journal that cannot be written is said there too
};

/// The MQTT bridge: `hrcplan run FILE --mqtt HOST:PORT`. Defined in mqtt.cpp.
struct MqttOptions {
    std::string host = "127.0.0.1";
    int port = 1883;
    std::string prefix;           ///< default hrcplan/JOB
    std::string client_id;        ///< default hrcplan:PREFIX
    bool client_id_given = false; ///< --client-id was given (an empty one is refused)
    double connect_timeout = 30;  ///< seconds to wait for the broker at start
    bool stay = false;            ///< keep serving after the job is finished
    bool take_over = false;       ///< start even if another bridge's status says online
};
int run_mqtt(const DriverOptions& options, const MqttOptions& mqtt, std::ostream& out,
             std::ostream& err);

} // namespace hrcplan::cli
