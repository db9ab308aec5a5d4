// The schedule state: an immutable value. Every transition (scheduler.hpp) takes
// a state by const reference and returns a new one; per-task data lives in
// persistent vectors, so a new state shares all but O(log n) of the old one.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/persistent.hpp>
#include <hrcplan/scenario.hpp>

#include <memory>
#include <string>
#include <unordered_set>
#include <variant>
#include <vector>

namespace hrcplan {

/// A task of the adapted graph: the job's top-level tasks keep their TaskId;
/// recovery copies inserted after failures get the next ids.
using NodeId = std::uint32_t;
inline constexpr NodeId no_node = 0xFFFFFFFFu;
inline constexpr ActorId no_actor = 0xFFFFFFFFu;

enum class Status : std::uint8_t { pending, running, done, failed };
[[nodiscard]] std::string_view to_string(Status s) noexcept;

enum class FailureKind : std::uint8_t { restorable, non_restorable };
[[nodiscard]] std::string_view to_string(FailureKind k) noexcept;

class State;
class StateCodec;
namespace detail {
struct Graph;
const Graph& graph_of(const State& s) noexcept;
} // namespace detail
namespace internal {
class Transient;
struct Derived;
} // namespace internal

/// Per task: status, who runs it, how often it failed and was recovered.
struct TaskRun {
    Status status = Status::pending;
    std::uint8_t restores = 0;    ///< restore paths inserted for it
    std::uint8_t corrections = 0; ///< correct paths inserted for it
    std::uint8_t failures = 0;    ///< restorable failures so far
    std::uint8_t needed = 0;      ///< derived, kept up to date by the transitions
    std::uint8_t abandons = 0;    ///< times it was abandoned while it ran (for explanations)
    ActorId actor = no_actor;     ///< while running
    friend bool operator==(const TaskRun&, const TaskRun&) = default;
};

/// How a choice point was decided (for explanations).
enum class DecidedBy : std::uint8_t { none, start, satisfied, reopened, correction };

struct Decision {
    std::int32_t alternative = -1; ///< -1: undecided
    DecidedBy by = DecidedBy::none;
    NodeId cause = no_node; ///< the task whose start or failure decided it
    friend bool operator==(const Decision&, const Decision&) = default;
};

struct StartOptions {
    /// The job's failure bound: past it, no recovery path is inserted any more and
    /// a failed task stays failed, so that every run is finite.
    int max_failures = 16;
};

/// A running task that stopped being of use (another alternative finished first,
/// a choice was decided or re-opened against it): the actor is freed and the task
/// is pending again, discarded (docs/semantics.md#10-abandoned-tasks).
struct Abandonment {
    NodeId task = no_node;
    ActorId actor = no_actor;
    /// In schedule(): how many of its assignments were made before this
    /// abandonment (the start that made the task useless is among them); 0 in observe().
    std::uint32_t after_starts = 0;
    friend bool operator==(const Abandonment&, const Abandonment&) = default;
};

class State {
  public:
    [[nodiscard]] const Job& job() const noexcept { return job_; }
    [[nodiscard]] const Scenario& scenario() const noexcept { return *scenario_; }
    [[nodiscard]] std::size_t node_count() const noexcept;
    [[nodiscard]] const TaskRun& run(NodeId n) const { return tasks_[n]; }
    [[nodiscard]] Status status(NodeId n) const { return tasks_[n].status; }
    [[nodiscard]] NodeId busy_with(ActorId a) const { return actor_task_.at(a); }
    [[nodiscard]] NodeId holder(ResourceId r) const { return resource_holder_[r]; }
    [[nodiscard]] const Decision& decision(std::size_t choice) const { return decisions_[choice]; }
    /// Every choice's decision, by choice point (shared with the states it came from).
    [[nodiscard]] const PersistentVector<Decision>& decisions() const noexcept {
        return decisions_;
    }
    [[nodiscard]] int failures() const noexcept { return failures_; }
    /// Of failures(), those of a task whose actor was lost while it ran: one loss
    /// event, counted once by the explorer's budget of failures and losses.
    [[nodiscard]] int loss_failures() const noexcept { return loss_failures_; }
    [[nodiscard]] const StartOptions& options() const noexcept { return options_; }
    [[nodiscard]] std::uint64_t step() const noexcept { return step_; }

    /// Bytes of this state not already in `seen` (which it then joins): summed over
    /// many states, what keeping all of them costs, structural sharing included.
    std::size_t memory_bytes(std::unordered_set<const void*>& seen) const;

    /// Same job, graph, scenario and per-task, per-actor, per-resource and choice data.
    friend bool operator==(const State& a, const State& b);

  private:
    // the transitions change a copy through a Transient (lib/core/transition.hpp)
    friend class internal::Transient;
    friend struct internal::Derived;
    friend class StateCodec; // hrcplan/codec.hpp: the exact packed form
    friend const detail::Graph& detail::graph_of(const State& s) noexcept;
    Job job_;
    std::shared_ptr<const detail::Graph> graph_;
    std::shared_ptr<const Scenario> scenario_ =
        std::make_shared<const Scenario>(); ///< shared until it changes
    PersistentVector<TaskRun> tasks_;
    std::vector<NodeId> actor_task_;
    PersistentVector<NodeId> resource_holder_;
    PersistentVector<Decision> decisions_;
    int failures_ = 0;
    int loss_failures_ = 0;
    StartOptions options_;
    std::uint64_t step_ = 0;
    // Derived data, kept so that the common events cost O(what changes) instead
    // of O(n); always equal to what
    // docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals derives (the
    // property tests check it against a reference at every step) and never compared.
    std::shared_ptr<const std::vector<bool>> achievable_;
    std::shared_ptr<const std::vector<NodeId>>
        ready_; ///< pending, needed, precedence met; scan order
};

// ------------------------------------------------------------------- events

struct Succeeded {
    std::string task;
};
struct Failed {
    std::string task;
    FailureKind kind = FailureKind::restorable;
};
struct ActorLost {
    std::string actor;
};
struct ActorJoined {
    std::string actor;
};
struct LevelChanged {
    std::string human;
    int level = 1;
};

/// What the task monitor reports. Tasks and actors are named as in the job
/// (`T4`, `T4.restore1.ask`), so that events can come from outside the process.
using Event = std::variant<Succeeded, Failed, ActorLost, ActorJoined, LevelChanged>;

[[nodiscard]] std::string describe(const Event& e);

/// A task started on an actor by `schedule`.
struct Assignment {
    NodeId task = no_node;
    ActorId actor = no_actor;
    friend bool operator==(const Assignment&, const Assignment&) = default;
};

} // namespace hrcplan
