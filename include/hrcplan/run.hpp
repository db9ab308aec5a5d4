/// @file
/// One step of the core, and a run as a fold over it (docs/architecture.md).
///
/// A move of a cell is an event (observe()) followed by every start it allows
/// (schedule()). step() is that move as one pure function: the new state and
/// what the cell must act on, as one ordered list of data. opening() is the first
/// move of a run (the starts before any event); replay() folds step() over a
/// list of events. The runtime's Cell, `simulate`'s event loop, the review page
/// and `replay` are all folds of step(); the searches, which branch on every
/// single start, use schedule_step() and observe_running() (scheduler.hpp).
#pragma once

#include <hrcplan/scheduler.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hrcplan {

/// What a step did, one thing at a time.
enum class EffectKind : std::uint8_t {
    /// the failure bound stopped a recovery: the failed task stays failed
    bound_reached,
    /// a running task of no more use: the cell stops it, its actor is free
    abandoned,
    /// a recovery copy was inserted (`task` is the copy, `serves` the task it serves)
    recovered,
    /// a pending task is no longer needed (and was not just abandoned)
    discarded,
    /// a task started on `actor`
    started,
    /// the job is finished
    finished,
    /// the job cannot go on (`why`)
    blocked,
};

/// `bound reached`, `abandoned`, `recovered`, `discarded`, `started`,
/// `finished`, `blocked`.
[[nodiscard]] std::string_view to_string(EffectKind kind) noexcept;

struct Effect {
    EffectKind kind{};
    NodeId task = no_node;    ///< abandoned, recovered, discarded, started
    ActorId actor = no_actor; ///< abandoned, started
    NodeId serves = no_node;  ///< recovered
    std::string why;          ///< blocked
    friend bool operator==(const Effect&, const Effect&) = default;
};

/// One move: an event (none for the opening move) and the starts it allowed.
///
/// `effects` are in the order the cell acts on them: the failure bound, then
/// what the event abandoned, the recovery copies, the discarded tasks (in node
/// order), the starts (each followed by what it abandoned), and last `finished`
/// or `blocked` when the job is so after the move.
struct Step {
    std::optional<Event> event; ///< none: the opening move
    State state;                ///< after the event and the starts
    std::vector<Effect> effects;
    /// The starts alone, in order (the `started` effects, as schedule() gives them).
    [[nodiscard]] std::vector<Assignment> assignments() const;
};

/// The opening move of a run: every start the initial state allows.
[[nodiscard]] Step opening(const State& initial);

/// The starts a state allows, as a move without an event: what step() does
/// after its event, for a driver that applies its events itself and reports
/// them in between (`simulate`). Discards are those of the starts only.
[[nodiscard]] Step schedule_move(const State& state);

/// One move: observe `event`, then start what it allows. An event that does not
/// fit is an InputError and nothing changed. O(observe + schedule + what changed).
[[nodiscard]] Result<Step> step(const State& state, const Event& event);

/// An event that did not fit, and why: where a run stopped.
struct Refusal {
    std::size_t index = 0; ///< of the event in the list replayed
    Event event;
    InputError error;
};

/// A run: the state before anything ran, its moves (the opening first), and the
/// first event that did not fit, if one did (the events after it are not applied).
struct Run {
    State initial;
    std::vector<Step> steps;
    std::optional<Refusal> refused;
    /// The state after the last move.
    [[nodiscard]] const State& last() const { return steps.back().state; }
};

/// start(), opening(), then step() over `events` until the first that does not fit.
/// An InputError only when the scenario does not fit the job.
[[nodiscard]] Result<Run> replay(const Job& job, const Scenario& scenario,
                                 std::span<const Event> events, StartOptions options = {});

} // namespace hrcplan
