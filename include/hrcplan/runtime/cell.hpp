/// @file
/// hrcplan::runtime's cell driver: the pure core (observe, schedule) with what a
/// cell controller needs around it — a crash-safe journal (fsync before acting,
/// resume), duplicate-id suppression, and the outputs of every transition as
/// typed values, in the order the cell must act on them. No JSON, no transport:
/// the controller reads events from where it likes (a bus, a PLC, a socket) and
/// acts on the outputs; <hrcplan/runtime/json.hpp> is the line protocol's codec.
#pragma once

#include <hrcplan/run.hpp>
#include <hrcplan/runtime/journal.hpp>
#include <hrcplan/runtime/types.hpp>

#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace hrcplan::runtime {

/// One step of a cell, as an observer sees it. The pointers and the span are
/// valid during the observer's call only.
struct Transition {
    /// The events accepted when it happened, the journal's included: 1, 2, ...
    /// for an event; for the opening (event null, after a resume's replayed
    /// events), the number the journal held (0 for a fresh run).
    std::size_t sequence = 0;
    const Event* event = nullptr;  ///< the event applied; null for the opening
    const EventId* id = nullptr;   ///< its id, if it had one
    const State* before = nullptr; ///< the state it applied to; null for the opening
    const Step* after = nullptr;   ///< the core's move: the new state and its effects
    /// what the cell acts on, in order; empty for an event replayed from the
    /// journal (the run that wrote it acted on it)
    std::span<const Output> outputs;
    bool replayed = false; ///< an event of the journal, replayed by a resume
};

/// An observer of a cell (like BehaviorTree.CPP's StdCoutLogger or FileLogger2):
/// called synchronously, in order, for every transition, and for every event
/// that changed nothing. It must not call the cell back.
class Observer {
  public:
    virtual ~Observer() = default;
    /// The opening, every replayed event, then every accepted event.
    virtual void on_transition(const Transition& t) = 0;
    /// An event not applied: an error (then `duplicate` is null), or a
    /// duplicate (then `error` is null). The default does nothing.
    virtual void on_refused(const Event& event, const EventId* id, const Error* error,
                            const Duplicate* duplicate);
};

/// A ready-made observer: one line of text per transition and per refused event
/// on a stream (`#3 succeeded(T2): start T4 on R (...); ...`). O(the line) each.
class StreamLogger final : public Observer {
  public:
    explicit StreamLogger(std::ostream& out) : out_(&out) {}
    void on_transition(const Transition& t) override;
    void on_refused(const Event& event, const EventId* id, const Error* error,
                    const Duplicate* duplicate) override;

  private:
    std::ostream* out_;
};

/// How a cell starts when it has no journal to go on from.
struct CellOptions {
    /// The scenario; none: every actor present, every human at the top of its
    /// levels. A resumed journal's own scenario wins; asking for another is an error.
    std::optional<Scenario> scenario;
    /// The run's failure bound (StartOptions::max_failures); a resumed journal's wins.
    int max_failures = 16;
    /// Append every accepted event to this file (empty: no journal). See Journal.
    std::string journal_path;
    /// Go on from the journal (which must be given): the state it records is rebuilt.
    bool resume = false;
};

/// A transition's result: an error (nothing changed) or the outputs, in order.
using Applied = Expected<std::vector<Output>>;

/// A job running in a cell. Move-only (it may own a journal).
class Cell {
  public:
    /// Opens a job whose text has SHA-256 `job_sha256` (sha256_hex() of the text;
    /// the journal's header records it, and a resume refuses another text).
    /// A `job_sha256` that is not 64 lowercase hex digits is ErrorKind::bad_argument.
    /// With options.journal_path, opens the journal first (Journal::open). O(n),
    /// plus the journal's replay on resume (one observe() + schedule() per event).
    [[nodiscard]] static Expected<Cell>
    open(Job job, std::string job_sha256, CellOptions options = {}, Observer* observer = nullptr);
    /// The same with a journal already opened (Journal::open): a controller that
    /// wants to look at the journal's scenario first. Its journal_path and resume
    /// are ignored.
    [[nodiscard]] static Expected<Cell> open(Job job, std::string job_sha256, CellOptions options,
                                             std::optional<Journal> journal,
                                             Observer* observer = nullptr);

    /// Applies one monitor event. In order: an id accepted before gives Duplicate
    /// (the same event) or ErrorKind::id_reused (another one); an event after the
    /// end, ErrorKind::finished; one observe() refuses, ErrorKind::rejected. All
    /// of these change nothing. Otherwise the event is appended to the journal
    /// and fsynced *before* anything is returned (a journal that cannot be
    /// written: ErrorKind::journal_io, and the cell refuses every later event),
    /// then scheduled: Accepted (with an id), then what to act on. O(n) like
    /// observe(), plus one write(2) and one fsync(2) with a journal, plus
    /// O(log ids) for an id.
    [[nodiscard]] Applied apply(const Event& event, std::optional<EventId> id = std::nullopt);

    /// What the opening brought: a fresh run's ScenarioChosen and first starts;
    /// a resumed run's Resumed, its Running tasks, and Finished or Blocked when it is.
    [[nodiscard]] const std::vector<Output>& opening() const noexcept { return opening_; }

    [[nodiscard]] const Job& job() const noexcept { return job_; }
    [[nodiscard]] const State& state() const noexcept { return cur_->state; }
    /// The last move (the opening, or the last event's): its state and effects.
    [[nodiscard]] const Step& current() const noexcept { return *cur_; }
    [[nodiscard]] const Scenario& scenario() const noexcept { return scenario_; }
    [[nodiscard]] int max_failures() const noexcept { return max_failures_; }
    [[nodiscard]] bool finished() const;
    /// Events accepted so far, the journal's included.
    [[nodiscard]] std::size_t accepted() const noexcept { return accepted_; }
    /// The journal, if the cell has one.
    [[nodiscard]] const Journal* journal() const noexcept {
        return journal_ ? &*journal_ : nullptr;
    }
    /// Observer of later transitions (null: none). Not owned.
    void set_observer(Observer* observer) noexcept { observer_ = observer; }

  private:
    Cell(Job job) : job_(std::move(job)) {}
    // the move's effects as outputs, in the words of the state after it
    std::vector<Output> report(const Step& step) const;

    Job job_;
    Scenario scenario_;
    int max_failures_ = 16;
    std::optional<Step> cur_;
    std::optional<Journal> journal_;
    bool broken_ = false;          ///< a journal write failed: nothing applies any more
    std::map<EventId, Event> ids_; ///< ids of accepted events -> the event
    std::size_t accepted_ = 0;
    std::vector<Output> opening_;
    Observer* observer_ = nullptr;
};

} // namespace hrcplan::runtime
