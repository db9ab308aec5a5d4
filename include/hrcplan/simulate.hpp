// A deterministic discrete-event run of the scheduler with the tasks' nominal
// durations and a scripted monitor: the engineer's way to watch a job before it is
// deployed. Pure: no clock, no I/O.
#pragma once

#include <hrcplan/scheduler.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace hrcplan {

/// What the scripted monitor reports.
struct SimulationScript {
    /// The n-th attempt of a task (by node name) gets the n-th outcome; attempts
    /// past the list succeed.
    std::map<std::string, std::vector<FailureKind>> failures;
    /// Actors lost at a time (a busy actor's task fails restorably).
    std::vector<std::pair<std::string, double>> losses;
    /// Actors that join (again) at a time.
    std::vector<std::pair<std::string, double>> joins;
    /// Safety net against scripts that never end: the run stops after this many events.
    std::size_t max_events = 1'000'000;
};

struct TraceEvent {
    double time = 0;
    std::string kind;  ///< start, succeeded, failed, choice, discarded, recovery, actor_lost,
                       ///< actor_joined, blocked, finished
    std::string task;  ///< when it concerns a task
    std::string actor; ///< when it concerns an actor
    std::string description;
};

struct ActorSummary {
    std::string name;
    ActorKind kind = ActorKind::human;
    int tasks = 0;               ///< attempts that succeeded
    double busy = 0;             ///< time spent on tasks, failed attempts included
    double wasted = 0;           ///< time spent on attempts that failed
    double idle = 0;             ///< present and not busy
    double present = 0;          ///< time present
    bool ever_present = false;   ///< present at some time of the run (at 0, or joined)
    double functional_delay = 0; ///< idle while its next task waited for another actor's work
};

/// Hoffman's objective fluency metrics (IEEE THMS 49(3), 2019), as fractions of
/// the makespan T. See docs/scheduler.md#simulation-and-fluency for the exact
/// definitions and the choices for several humans and robots.
struct Fluency {
    double human_idle = 0;
    double robot_idle = 0;
    double concurrent_activity = 0;
    double functional_delay = 0;
};

struct SimulationSummary {
    bool finished = false;
    std::string blocked; ///< the reason, when not finished
    double makespan = 0;
    double wasted = 0;
    std::vector<ActorSummary> actors;
    Fluency fluency;
};

struct Simulation {
    std::vector<TraceEvent> events;
    SimulationSummary summary;
    State final_state;
};

/// Runs the job to its end (finished or blocked). Deterministic: the earliest
/// ending task reports first, ties in scan order. The scenario must fit the job
/// (see start()); otherwise the error says why.
[[nodiscard]] Result<Simulation> simulate(const Job& job, const Scenario& scenario,
                                          const SimulationScript& script,
                                          StartOptions options = {});

} // namespace hrcplan
