// Relevance (docs/checks.md#relevance): is a task in some minimal plan
// (docs/semantics.md#2-scenarios-admissibility-plans)? Deciding it
// is NP-hard in general; a greedy certificate settles most tasks
// (docs/semantics.md#check-asks-about-plans-not-time-issue-12), Z3 decides the rest.
#pragma once

#include <hrcplan/job.hpp>

#include <vector>

namespace hrcplan::verify {

/// Top-level tasks that are in no minimal plan (they can never be useful), in
/// definition order. A plan P is minimal iff no task but the final one can be
/// dropped from it: if a smaller plan Q existed, a task of P \ Q that no other
/// task of P \ Q names could be dropped. So each question is one quantifier-free
/// SAT query on one solver, with the task as an assumption.
[[nodiscard]] std::vector<TaskId> irrelevant_tasks(const Job& job);

} // namespace hrcplan::verify
