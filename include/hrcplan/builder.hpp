// Building a job in C++ instead of the job language: the same spec, the same
// validation (build_job), and the same diagnostics. Above the parser: a
// precedence given as text is parsed in the job language.
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/job.hpp>
#include <hrcplan/spec.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hrcplan {

/// Programmatic construction with the same validation as the parser.
class TaskDef {
  public:
    /// `who` is an actor name, `any human` or `any robot`.
    TaskDef(std::string id, std::string description, std::string_view who);
    TaskDef& after(FormulaSpec f);
    /// Parses `f` in the job language (`(T3 & T4) | T5`); errors surface in build().
    TaskDef& after(std::string_view f);
    TaskDef& level(int l);
    TaskDef& duration(double d);
    TaskDef& uses(std::vector<std::string> resources);
    TaskDef& retries(int n);
    TaskDef& final(bool f = true);
    TaskDef& restore(std::vector<TaskDef> tasks);
    TaskDef& correct(std::vector<TaskDef> tasks);
    [[nodiscard]] const TaskSpec& spec() const noexcept { return spec_; }

  private:
    friend class JobBuilder;
    TaskSpec spec_;
    Diagnostics pending_;
};

struct BuildResult {
    std::optional<Job> job;
    Diagnostics diagnostics;
};

class JobBuilder {
  public:
    explicit JobBuilder(std::string name);
    JobBuilder& human(std::string name, int min_level = 1, int max_level = 1,
                      bool optional = false);
    JobBuilder& robot(std::string name, bool optional = false);
    JobBuilder& task(TaskDef t);
    [[nodiscard]] BuildResult build() const;
    [[nodiscard]] const JobSpec& spec() const noexcept { return spec_; }

  private:
    JobSpec spec_;
    Diagnostics pending_;
};

} // namespace hrcplan
