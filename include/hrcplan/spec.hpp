// JobSpec: the unvalidated description of a job, as the parser reads it from text
// or as a program writes it through JobBuilder. `build_job` (job.hpp) validates a
// spec with the same rules whichever way it came, and turns it into a Job value.
#pragma once

#include <hrcplan/diagnostics.hpp>

#include <optional>
#include <string>
#include <vector>

namespace hrcplan {

/// Brackets may nest this deep in a precedence formula; deeper is an error, not a
/// stack overflow (the parser and build_job both refuse it).
inline constexpr int max_formula_depth = 64;

enum class ActorKind : std::uint8_t { human, robot };

[[nodiscard]] std::string_view to_string(ActorKind k) noexcept;

/// A precedence formula as written: a positive Boolean formula over task ids.
struct FormulaSpec {
    enum class Kind : std::uint8_t { ref, truth, all, any }; // any = `|`, all = `&`
    Kind kind = Kind::truth;
    std::string id;                    ///< for ref
    std::vector<FormulaSpec> operands; ///< for all / any
    SourcePos pos;

    [[nodiscard]] static FormulaSpec ref(std::string id, SourcePos pos = {});
    [[nodiscard]] static FormulaSpec truth(SourcePos pos = {});
    [[nodiscard]] static FormulaSpec all(std::vector<FormulaSpec> ops, SourcePos pos = {});
    [[nodiscard]] static FormulaSpec any(std::vector<FormulaSpec> ops, SourcePos pos = {});

    friend bool operator==(const FormulaSpec& a, const FormulaSpec& b) {
        return a.kind == b.kind && a.id == b.id && a.operands == b.operands;
    }
};

/// `a & b` and `a | b` for building formulas in C++; nested same operators flatten,
/// as the parser does.
[[nodiscard]] FormulaSpec operator&(FormulaSpec a, FormulaSpec b);
[[nodiscard]] FormulaSpec operator|(FormulaSpec a, FormulaSpec b);

struct ActorSpec {
    std::string name;
    ActorKind kind = ActorKind::human;
    std::optional<std::pair<int, int>> levels; ///< humans only; default 1..1
    bool optional = false;
    SourcePos pos, levels_pos;
    std::vector<std::string> comments; ///< `#` lines just before it (kept by fmt)
    std::string trailing_comment;      ///< a `#` comment after it on its last line
};

/// Who does a task: a named actor, or the first free admissible actor of a kind.
struct WhoSpec {
    bool any = false;
    ActorKind kind = ActorKind::human; ///< for any
    std::string actor;                 ///< for a named actor
    SourcePos pos;
};

struct TaskSpec {
    std::string id;
    std::string description;
    WhoSpec who;
    std::optional<FormulaSpec> after;
    std::optional<int> level;
    std::optional<double> duration;
    std::vector<std::string> uses;
    std::optional<int> retries;
    bool final = false;
    bool has_recovery = false; ///< a `{ ... }` recovery section was written
    std::optional<std::vector<TaskSpec>> restore;
    std::optional<std::vector<TaskSpec>> correct;
    SourcePos pos, level_pos, duration_pos, uses_pos, retries_pos, final_pos;
    std::vector<std::string> comments; ///< top-level tasks only
    std::string trailing_comment;
};

struct JobSpec {
    std::string name;
    std::vector<ActorSpec> actors;
    std::vector<TaskSpec> tasks;
    SourcePos pos;
    std::vector<std::string> comments;     ///< before `job`
    std::string trailing_comment;          ///< on the `job` line
    std::vector<std::string> end_comments; ///< after the last declaration
};

} // namespace hrcplan
