// Recovery (docs/semantics.md#9-recovery): a failed task is restored and retried, corrected
// around, or failed; the graph grows by a copy of its recovery block.
#include "transition.hpp"

#include <algorithm>

namespace hrcplan::internal {

namespace {

// After the graph grew: per-node and per-choice vectors follow it.
void install_graph(Transient& t, detail::Graph g,
                   const std::vector<std::pair<std::uint32_t, Decision>>& preset) {
    auto tasks = t.tasks().to_vector();
    tasks.resize(g.nodes.size());
    auto decisions = t.decisions().to_vector();
    decisions.resize(g.choices.size());
    for (const auto& [id, d] : preset)
        decisions[id] = d;
    t.tasks() = PersistentVector<TaskRun>(tasks);
    t.decisions() = PersistentVector<Decision>(decisions);
    t.graph() = detail::shared_graph(std::move(g)); // one copy of equal graphs
}

} // namespace

// docs/semantics.md#9-recovery: restore and retry, correct around, or fail. A task whose
// actor was lost (`lost`) is restored and retried even with no retries left:
// the task did not fail, its actor left (the decision "a busy actor's loss
// retries its task" there).
void fail(Transient& t, NodeId x, FailureKind kind, bool lost) {
    const State& s = t.view();
    const Job& job = s.job();
    release(t, x);
    int& failures = t.failures();
    ++failures;
    if (lost)
        ++t.loss_failures();
    TaskRun run = s.run(x);
    run.actor = no_actor;
    TaskId o = graph_of(s).nodes[x].origin;
    bool within = failures <= s.options().max_failures;
    const bool recoverable =
        (kind == FailureKind::restorable && (lost || run.failures < job.retries(o))) ||
        job.correct_block(o) != no_block;
    if (!within && recoverable)
        t.bound_stopped();
    if (within && kind == FailureKind::restorable && (lost || run.failures < job.retries(o))) {
        if (!lost)
            ++run.failures;
        run.status = Status::pending;
        BlockId b = job.restore_block(o);
        if (b != no_block) {
            ++run.restores;
            detail::Graph g = graph_of(s);
            auto ids = detail::insert_block(job, g, b, x, run.restores, 0);
            g.nodes[x].formula =
                detail::and_with(g, g.nodes[x].formula, detail::block_exit_copies(job, b, ids));
            detail::analyse(job, g);
            install_graph(t, std::move(g), {});
        }
        t.tasks() = t.tasks().set(x, run);
        return;
    }
    run.status = Status::failed;
    BlockId b = job.correct_block(o);
    if (within && b != no_block) {
        ++run.corrections;
        detail::Graph g = graph_of(s);
        auto ids = detail::insert_block(job, g, b, x, run.corrections, g.nodes[x].formula);
        const std::vector<NodeId> exits = detail::block_exit_copies(job, b, ids);
        std::vector<std::uint32_t> made;
        std::vector<NodeId> users(g.dependents_of(x).begin(), g.dependents_of(x).end());
        for (NodeId user : users)
            g.nodes[user].formula = detail::replace_ref(g, g.nodes[user].formula, x, exits, made);
        // a goal corrected: the job finishes when the correction's exits are done
        if (auto it = std::find(g.goals.begin(), g.goals.end(), x); it != g.goals.end()) {
            g.goals.erase(it);
            g.goals.insert(g.goals.end(), exits.begin(), exits.end());
        }
        detail::analyse(job, g);
        std::vector<std::pair<std::uint32_t, Decision>> preset;
        for (std::uint32_t c : made)
            preset.emplace_back(c, Decision{1, DecidedBy::correction, x});
        install_graph(t, std::move(g), preset);
    }
    t.tasks() = t.tasks().set(x, run);
}

} // namespace hrcplan::internal
