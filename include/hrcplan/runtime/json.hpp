/// @file
/// The JSON codec of hrcplan::runtime: the line protocol of `hrcplan run` and of
/// the MQTT bridge (one JSON object a line), and the journal's header. The only
/// public header of hrcplan that includes nlohmann/json.hpp: a program that
/// includes it needs nlohmann_json 3 (find_package(nlohmann_json 3); the
/// installed package's hrcplan::runtime_json target links both). The functions
/// are compiled into hrcplan::runtime, which uses them for its journal.
#pragma once

#include <hrcplan/runtime/types.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace hrcplan::runtime {

/// The deepest nesting of arrays and objects that parse_json() accepts. An event,
/// a journal line or a trace line nests 3 deep at most.
inline constexpr std::size_t max_json_depth = 64;

/// One JSON text, strictly, or a discarded value (`is_discarded()`) with the
/// reason in `why`: not JSON (also trailing bytes, and a NUL byte anywhere),
/// arrays and objects nested deeper than max_json_depth (refused before any value
/// is built, so that neither parsing nor destroying it recurses over the input's
/// depth), or a key that appears twice in one object. Every reader of hrcplan's
/// JSON lines (events, MQTT messages, journals, traces) parses with it.
[[nodiscard]] nlohmann::json parse_json(std::string_view text, std::string* why = nullptr);

/// A value as an error message quotes it: its JSON text, cut after 60 bytes (and
/// never inside a UTF-8 sequence).
[[nodiscard]] std::string shown_json(const nlohmann::json& v);

/// A monitor event from one JSON object, or why not. Every value must fit its
/// type exactly (no narrowing, no defaults), and a field the event does not have
/// is an error. An optional "id" (string or integer) names the event for
/// duplicate suppression (event_id()). O(the object).
[[nodiscard]] Result<Event> parse_event(const nlohmann::json& j);

/// The "id" of an event object, when it has one of the right type (string or integer).
[[nodiscard]] std::optional<EventId> event_id(const nlohmann::json& j);

/// `{"event":"succeeded","task":"T1"}`: what parse_event() reads back.
[[nodiscard]] nlohmann::json to_json(const Event& e);
/// A string or an integer.
[[nodiscard]] nlohmann::json to_json(const EventId& id);
/// An output line: `{"event":"start","task":...,"actor":...,"description":...}`,
/// `{"event":"discarded",...}`, ... For Accepted and Duplicate, `line` (when
/// given) is the input line's number, as `hrcplan run` writes it.
[[nodiscard]] nlohmann::json to_json(const Output& o,
                                     std::optional<std::size_t> line = std::nullopt);

/// `{"present":[names],"levels":{name:level}}`.
[[nodiscard]] nlohmann::json scenario_json(const Job& job, const Scenario& s);

/// The scenario of a journal's header (or of replay's `scenario` line), strictly:
/// known actors, each present once, every non-optional actor present, integer
/// levels in each human's range. `levels` may omit actors when `all_levels` is false.
[[nodiscard]] Result<Scenario> scenario_from_json(const Job& job, const nlohmann::json& present,
                                                  const nlohmann::json& levels, bool all_levels);

/// A journal's header payload (without its checksum: journal_line() adds it).
[[nodiscard]] nlohmann::json journal_header(const Job& job, std::string_view job_sha256,
                                            const Scenario& s, int max_failures);

} // namespace hrcplan::runtime
