// Pictures a reviewer reads: the job's graph through Graphviz (coloured by a
// run, when there is one), and a run as a Gantt chart, both as SVG.
#pragma once

#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/pictures.hpp>

#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace hrcplan::cli {

/// Runs Graphviz's `dot -Tsvg` on a graph; nullopt and `why` when it fails.
std::optional<std::string> graphviz_svg(const std::string& dot, std::string& why);

/// Marks built from a run's events, one at a time: `kind` is start, running,
/// succeeded, failed, discarded or recovery; `node` a task or a recovery copy
/// (`T4.restore1.ask` counts for `T4.restore.ask`). apply() is false for a name
/// that is not the job's.
class TraceMarks {
  public:
    explicit TraceMarks(const Job& job);
    bool apply(const std::string& kind, const std::string& node);
    /// An attempt of `node` ended without a word on how (a run's output says
    /// only what starts): a running task is done.
    void ended(const std::string& node);
    /// `node` started again: an attempt before failed or was interrupted.
    void retried(const std::string& node);
    [[nodiscard]] const std::map<std::string, verify::TaskMark>& marks() const { return marks_; }

  private:
    const Job& job_;
    std::map<std::string, TaskId> known_;
    std::map<std::string, verify::TaskMark> marks_;
};

/// What happened to each task in a trace: JSON lines (`simulate --json`, the
/// output or journal of `hrcplan run`, replay's traces) or replay's plain
/// `START END ACTOR TASK` lines. Recovery copies (`T4.restore1.ask`) count for
/// their block's task (`T4.restore.ask`). nullopt, with file:line:column
/// diagnostics on `err`, when a line is neither. A run's output names only the
/// starts: an attempt ended when its actor starts another task or the job
/// finishes (done), and failed when its task starts again or a recovery serves it.
std::optional<std::map<std::string, verify::TaskMark>> marks_from_trace(const Job& job,
                                                                        const std::string& file,
                                                                        const std::string& text,
                                                                        std::ostream& err);

/// A run as a Gantt chart: a lane per actor, each attempt a bar (failed ones
/// red and crossed, recovery tasks blue, interrupted ones orange), absences
/// shaded, failures and recoveries marked on the time axis, a legend. The page
/// is self-contained SVG. `title` goes on top.
std::string gantt_svg(const Job& job, const std::vector<TraceEvent>& events, double makespan,
                      const std::string& title);

/// `&`, `<`, `>`, `"` and `'` as XML entities.
std::string xml_escape(std::string_view s);

} // namespace hrcplan::cli
