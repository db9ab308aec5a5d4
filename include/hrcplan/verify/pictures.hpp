// Pictures of a job for a reviewer: the AND/OR graph for Graphviz (DOT), coloured
// by actor or by what happened in a run. The command line draws it as SVG, beside
// the Gantt chart of a run (tools/cli/pictures.hpp).
#pragma once

#include <hrcplan/job.hpp>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace hrcplan::verify {

/// What happened to a task in a run, for colouring the graph.
struct TaskMark {
    /// discarded: dropped before it ran (an alternative not taken); abandoned:
    /// dropped while it ran (its choice was decided for another way), the work lost
    enum class Outcome {
        untouched,
        running,
        done,
        failed,
        discarded,
        abandoned
    } outcome = Outcome::untouched;
    bool failed_once = false; ///< some attempt failed (then perhaps done)
    bool recovery = false;    ///< a recovery block's task that a failure brought in
};

struct DotOptions {
    /// by qualified task id (`T4`, `T4.restore.ask`); empty: colour by actor
    std::map<std::string, TaskMark> marks;
    bool legend = true;
    /// more legend entries: a label and the DOT attributes of its sample box
    std::vector<std::pair<std::string, std::string>> extra_legend;
    /// automatic: left to right while the longest precedence chain fits a page
    /// (at most 8 tasks, or no longer than the widest rank), else top to bottom,
    /// so that a long job grows down the page instead of into a strip
    enum class Direction { automatic, left_right, top_bottom } direction = Direction::automatic;
};

/// The direction that Direction::automatic picks for `job`. O(tasks + references).
[[nodiscard]] DotOptions::Direction dot_direction(const Job& job);

/// The AND/OR graph for Graphviz: tasks as boxes coloured by actor (human,
/// robot, either) with their level, `&` and `|` nodes, choice points (`|` with
/// a diamond), recovery blocks as clusters. With marks, tasks are coloured by
/// what happened to them instead, and the legend says how.
[[nodiscard]] std::string export_dot(const Job& job, const DotOptions& options = {});

} // namespace hrcplan::verify
