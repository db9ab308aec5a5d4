/// @file
/// The values of hrcplan::runtime: an event's id, an error, and what a transition
/// brings (the outputs a cell acts on), as typed values. No JSON here: the line
/// protocol's codec is <hrcplan/runtime/json.hpp>.
#pragma once

#include <hrcplan/scheduler.hpp>

#include <compare>
#include <concepts>
#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace hrcplan::runtime {

/// The name a monitor gives an event, so that an event delivered twice (MQTT's
/// QoS 1 is at least once) is applied once: a string or an integer, compared
/// type and all (`"1"` is not `1`, 18446744073709551615 is not -1).
class EventId {
  public:
    EventId(std::string text) : v_(std::move(text)) {}
    EventId(const char* text) : v_(std::string(text)) {}
    /// Any integer; a non-negative one equals the same value of any other type.
    template <std::integral I>
    requires(!std::same_as<I, bool> && !std::same_as<I, char>) EventId(I n) {
        if constexpr (std::is_signed_v<I>) {
            if (n < 0)
                v_ = static_cast<std::int64_t>(n);
            else
                v_ = static_cast<std::uint64_t>(n);
        } else {
            v_ = static_cast<std::uint64_t>(n);
        }
    }
    [[nodiscard]] bool is_string() const noexcept { return v_.index() == 0; }
    /// The string, when it is one.
    [[nodiscard]] const std::string* string() const noexcept { return std::get_if<0>(&v_); }
    /// As the line protocol writes it: a JSON string (quoted, escaped; bytes that
    /// are not UTF-8 replaced by U+FFFD) or a decimal integer.
    [[nodiscard]] std::string text() const;
    /// The value: a string, a negative integer, or a non-negative one.
    [[nodiscard]] const std::variant<std::string, std::int64_t, std::uint64_t>&
    value() const noexcept {
        return v_;
    }
    friend bool operator==(const EventId&, const EventId&) = default;
    friend auto operator<=>(const EventId& a, const EventId& b) { return a.v_ <=> b.v_; }

  private:
    std::variant<std::string, std::int64_t, std::uint64_t> v_;
};

/// What went wrong. An error from Cell::apply changed nothing: the state, the
/// journal and the ids seen are as they were.
enum class ErrorKind {
    rejected,   ///< the event does not fit the state (observe() refused it), or its id is not UTF-8
    id_reused,  ///< the id was accepted before, for another event
    finished,   ///< the job is finished: no event applies any more
    journal_io, ///< the journal cannot be opened, locked, read, cut or written
    journal_in_use,  ///< another process holds the journal's lock
    journal_exists,  ///< a journal that is not empty, opened without resume
    journal_damaged, ///< the journal fails a check, or does not replay through the core
    scenario,        ///< the scenario does not fit the job (or the journal's)
    bad_argument,    ///< a malformed argument: the job's SHA-256 is not 64 hex digits
};

/// An error value: its kind and why, in the job's words.
struct Error {
    ErrorKind kind = ErrorKind::rejected;
    std::string message;
};

/// A value or an Error.
template <class T> class Expected {
  public:
    Expected(T value) : v_(std::move(value)) {}
    Expected(Error e) : v_(std::move(e)) {}
    [[nodiscard]] bool ok() const noexcept { return v_.index() == 0; }
    [[nodiscard]] T& value() & { return std::get<0>(v_); }
    [[nodiscard]] const T& value() const& { return std::get<0>(v_); }
    /// The value, moved out: by value, so that `for (auto& o : cell.apply(e).value())`
    /// is safe (a reference into the temporary Expected would dangle).
    [[nodiscard]] T value() && { return std::get<0>(std::move(v_)); }
    [[nodiscard]] const Error& error() const { return std::get<1>(v_); }

  private:
    std::variant<T, Error> v_;
};

// ------------------------------------------------------------------ outputs
// What a transition brings, in the order the cell must act on it. Tasks and
// actors are named as in the job (`T4`, `T4.restore1.ask`).

/// The scenario a fresh run starts in (the first output of Cell::open).
struct ScenarioChosen {
    std::vector<std::string> present;                ///< the actors present, in job order
    std::vector<std::pair<std::string, int>> levels; ///< every actor's level, in job order
    std::string description;                         ///< describe(job, scenario)
    friend bool operator==(const ScenarioChosen&, const ScenarioChosen&) = default;
};
/// Start `task` on `actor`.
struct Start {
    std::string task, actor, description;
    friend bool operator==(const Start&, const Start&) = default;
};
/// A pending task that is of no more use (it is never started).
struct Discarded {
    std::string task, why;
    friend bool operator==(const Discarded&, const Discarded&) = default;
};
/// A recovery copy inserted after a failure, serving `serves`.
struct Recovery {
    std::string task, serves;
    friend bool operator==(const Recovery&, const Recovery&) = default;
};
/// A running task of no more use: the cell stops it; its actor is free.
struct Abandoned {
    std::string task, actor, why;
    friend bool operator==(const Abandoned&, const Abandoned&) = default;
};
/// The failure bound is reached: no recovery path is inserted any more.
struct FailureBound {
    int max_failures = 0;
    std::string why;
    friend bool operator==(const FailureBound&, const FailureBound&) = default;
};
/// The job is finished (`task`: the final task).
struct Finished {
    std::string task;
    friend bool operator==(const Finished&, const Finished&) = default;
};
/// The job cannot go on, and why.
struct Blocked {
    std::string why;
    friend bool operator==(const Blocked&, const Blocked&) = default;
};
/// The event with this id is accepted (on disk first, with a journal).
struct Accepted {
    EventId id;
    friend bool operator==(const Accepted&, const Accepted&) = default;
};
/// The event with this id was accepted before: acknowledged, not applied again.
struct Duplicate {
    EventId id;
    friend bool operator==(const Duplicate&, const Duplicate&) = default;
};
/// A run resumed from its journal, which held `events` events.
struct Resumed {
    std::size_t events = 0;
    friend bool operator==(const Resumed&, const Resumed&) = default;
};
/// After a resume: `task` is still running on `actor` (the cell did not stop it).
struct Running {
    std::string task, actor;
    friend bool operator==(const Running&, const Running&) = default;
};

/// One output of a transition.
using Output = std::variant<ScenarioChosen, Start, Discarded, Recovery, Abandoned, FailureBound,
                            Finished, Blocked, Accepted, Duplicate, Resumed, Running>;

/// One line of text, for a log: `start T2 on R (fit the cover)`, `discarded T6: ...`.
[[nodiscard]] std::string describe(const Output& output);

} // namespace hrcplan::runtime
