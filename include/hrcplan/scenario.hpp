// Scenarios: which actors are present and at what level each human works
// (docs/semantics.md#2-scenarios-admissibility-plans), and the declared space of them.
#pragma once

#include <hrcplan/job.hpp>

#include <string>
#include <vector>

namespace hrcplan {

struct Scenario {
    std::vector<bool> present; ///< per actor
    std::vector<int> level;    ///< per actor; meaningful for humans

    friend bool operator==(const Scenario&, const Scenario&) = default;
};

/// Every actor present, every human at the top of its levels.
[[nodiscard]] Scenario full_scenario(const Job& job);

/// Can some actor present in `s` take task t at its level? O(actors).
[[nodiscard]] bool admissible(const Job& job, TaskId t, const Scenario& s);

/// Can actor a take task t in s (present, the right kind or name, level enough)?
[[nodiscard]] bool can_take(const Job& job, TaskId t, ActorId a, const Scenario& s);

/// Why no actor of s can take t, in the job's words: `B needs R (absent)`,
/// `C needs level 3`, `D needs a robot (none present)`. Empty when admissible.
[[nodiscard]] std::string inadmissible_reason(const Job& job, TaskId t, const Scenario& s);

/// `without R, H at level 1`; `with every actor` when nothing is absent and
/// there is no human.
[[nodiscard]] std::string describe(const Job& job, const Scenario& s);

/// Is s in the declared space (only optional actors absent, levels in range)?
[[nodiscard]] bool in_space(const Job& job, const Scenario& s);

/// The number of distinct scenarios of the declared space (an absent human's level
/// does not count). Saturates at SIZE_MAX.
[[nodiscard]] std::size_t scenario_space_size(const Job& job);

/// Every scenario of the declared space, richest first (all present, top levels),
/// when there are at most `limit`; otherwise empty.
[[nodiscard]] std::vector<Scenario> scenario_space(const Job& job, std::size_t limit = 1u << 16);

/// a <= b: every actor present in a is present in b, and every human present in
/// both works at a level no higher in a. Feasibility is monotone in this order.
[[nodiscard]] bool dominated_by(const Job& job, const Scenario& a, const Scenario& b);

} // namespace hrcplan
