// An oracle that decides on its own (issue 16). It follows a run from the job,
// the scenario and the history of starts and events alone, and recomputes every
// choice decision, Needed, achievability, the level rule, the scan order, the
// next start of the definition-order scan, abandonment, retries and the failure
// count straight from docs/semantics.md sections 4 to 10. It never reads the
// state's decisions, Needed, ready list, statuses, scan order or failure counts.
//
// What it does take from the core: the adapted graph's *structure* after a
// recovery (the copies' nodes and formulas and the choice point ids, so that its
// decisions can be compared choice by choice). Even that it checks on its own:
// the copies serve the failed task and copy its block, a restore leaves the task
// waiting for every exit of its copy, a correction turns every reference to the
// task into a new choice `t | exits`, and the goals follow a corrected goal.
// Exclusive sets and equivalents are recomputed from the graph (reference.hpp).
#pragma once

#include "reference.hpp"

#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>

#include <rapidcheck.h>

#include <algorithm>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace hrcplan::oracle {

using detail::Graph;

class Oracle {
  public:
    Oracle(const Job& job, const Scenario& sc, int max_failures, const State& initial)
        : job_(job), scenario_(sc), max_failures_(max_failures) {
        // the initial graph is the job's own: its structure is the job's formulas
        graph_ = std::make_shared<Graph>(hrcplan::detail::graph_of(initial));
        RC_ASSERT(graph_->nodes.size() == job.top_level_count());
        for (TaskId t = 0; t < job.top_level_count(); ++t)
            RC_ASSERT(graph_->nodes[t].name == std::string(job.id(t)));
        goals_ = {job.final_task()};
        grow();
        busy_.assign(job.actor_count(), no_node);
        holder_.assign(job.resource_count(), no_node);
        normalize();
    }

    // ------------------------------------------------------------ queries

    [[nodiscard]] const Graph& graph() const { return *graph_; }
    [[nodiscard]] Status status(NodeId x) const { return status_[x]; }
    [[nodiscard]] int decision(std::uint32_t c) const { return decision_[c]; }
    [[nodiscard]] int failures() const { return failures_; }
    [[nodiscard]] const std::vector<NodeId>& goals() const { return goals_; }

    [[nodiscard]] bool done(NodeId x) const { return status_[x] == Status::done; }
    [[nodiscard]] bool holds_on_done(FormulaView f) const {
        return evaluate(f, [&](TaskId u) { return done(u); });
    }

    /// Section 6, by a fixpoint in node order (no topological order is assumed).
    [[nodiscard]] std::vector<bool> achievable() const {
        const Graph& g = *graph_;
        std::vector<bool> ach(g.nodes.size(), false);
        for (bool changed = true; changed;) {
            changed = false;
            for (NodeId t = 0; t < g.nodes.size(); ++t) {
                if (ach[t])
                    continue;
                bool v = status_[t] == Status::done || status_[t] == Status::running ||
                         (status_[t] == Status::pending &&
                          admissible(job_, g.nodes[t].origin, scenario_) &&
                          evaluate(g.formula(t), [&](TaskId u) { return bool(ach[u]); }));
                if (v) {
                    ach[t] = true;
                    changed = true;
                }
            }
        }
        return ach;
    }

    [[nodiscard]] bool alt_achievable(std::uint32_t root, const std::vector<bool>& ach) const {
        return evaluate(FormulaView(&graph_->formulas[root]),
                        [&](TaskId u) { return bool(ach[u]); });
    }

    /// The tasks that f makes needed (section 6): under `&`, in the chosen
    /// alternative of a decided `|`, in the achievable alternatives of an undecided
    /// one, or all of them when none is achievable.
    void named(FormulaView f, const std::vector<bool>& ach, std::vector<NodeId>& out) const {
        switch (f.kind()) {
        case FormulaView::Kind::truth:
            return;
        case FormulaView::Kind::ref:
            out.push_back(f.task());
            return;
        case FormulaView::Kind::all:
            for (FormulaView op : f)
                named(op, ach, out);
            return;
        case FormulaView::Kind::any: {
            int d = decision_[graph_->choice_at[graph_->offset(f)]];
            std::vector<FormulaView> ops(f.begin(), f.end());
            bool some = false;
            for (FormulaView op : ops)
                some = some || alt_achievable(graph_->offset(op), ach);
            for (std::size_t i = 0; i < ops.size(); ++i)
                if (d == static_cast<int>(i) ||
                    (d < 0 && (!some || alt_achievable(graph_->offset(ops[i]), ach))))
                    named(ops[i], ach, out);
            return;
        }
        }
    }

    [[nodiscard]] std::vector<bool> needed() const {
        auto ach = achievable();
        std::vector<bool> need(graph_->nodes.size(), false);
        std::vector<NodeId> stack;
        for (NodeId goal : goals_)
            if (status_[goal] == Status::pending && !need[goal]) {
                need[goal] = true;
                stack.push_back(goal);
            }
        while (!stack.empty()) {
            NodeId t = stack.back();
            stack.pop_back();
            std::vector<NodeId> out;
            named(graph_->formula(t), ach, out);
            for (NodeId u : out)
                if (status_[u] == Status::pending && !need[u]) {
                    need[u] = true;
                    stack.push_back(u);
                }
        }
        return need;
    }

    /// Scan order (section 8): top-level tasks in definition order, each preceded
    /// by the copies that serve it in insertion order, a copy's own copies first.
    [[nodiscard]] std::vector<NodeId> scan_order() const {
        std::vector<NodeId> out;
        const Graph& g = *graph_;
        auto emit = [&](auto&& self, NodeId n) -> void {
            for (NodeId c = 0; c < g.nodes.size(); ++c)
                if (serves_[c] == n)
                    self(self, c);
            out.push_back(n);
        };
        for (NodeId t = 0; t < job_.top_level_count(); ++t)
            emit(emit, t);
        return out;
    }

    [[nodiscard]] std::vector<NodeId> ready() const {
        auto need = needed();
        std::vector<NodeId> out;
        for (NodeId x : scan_order())
            if (status_[x] == Status::pending && need[x] && holds_on_done(graph_->formula(x)))
                out.push_back(x);
        return out;
    }

    [[nodiscard]] const std::set<NodeId>& equivalents(NodeId x) const { return equivalents_[x]; }

    [[nodiscard]] int level_of(NodeId x) const { return job_.level(graph_->nodes[x].origin); }
    [[nodiscard]] bool human_task(NodeId x) const {
        return job_.is_human_task(graph_->nodes[x].origin);
    }

    /// Clause 1 of the level rule (section 7): only equivalents operator a can take.
    [[nodiscard]] bool level_rule(NodeId x, ActorId a, const std::vector<bool>& need,
                                  const std::vector<bool>& ach) const {
        const int level = scenario_.level[a];
        for (NodeId e : equivalents(x))
            if (human_task(e) && can_take(job_, graph_->nodes[e].origin, a, scenario_) && need[e] &&
                ach[e] && level_of(x) < level_of(e) && level_of(e) <= level)
                return false;
        return true;
    }

    [[nodiscard]] bool resources_free(NodeId x) const {
        for (ResourceId r : job_.resources(graph_->nodes[x].origin))
            if (holder_[r] != no_node)
                return false;
        return true;
    }

    /// Clause 2, the team clause (section 7).
    [[nodiscard]] bool held_by_team(NodeId x, ActorId a, const std::vector<bool>& need,
                                    const std::vector<bool>& ach) const {
        for (NodeId e : equivalents(x)) {
            if (!human_task(e) || level_of(e) <= level_of(x) || status_[e] != Status::pending ||
                !need[e] || !ach[e] || !holds_on_done(graph_->formula(e)) || !resources_free(e))
                continue;
            for (ActorId b = 0; b < job_.actor_count(); ++b)
                if (b != a && job_.actor(b).kind == ActorKind::human && busy_[b] == no_node &&
                    can_take(job_, graph_->nodes[e].origin, b, scenario_) &&
                    level_rule(e, b, need, ach))
                    return true;
        }
        return false;
    }

    /// Would the level rule (both clauses) keep human a from x now?
    [[nodiscard]] bool held_back(NodeId x, ActorId a) const {
        auto need = needed();
        auto ach = achievable();
        return !level_rule(x, a, need, ach) || held_by_team(x, a, need, ach);
    }

    /// The next start of the definition-order scan (sections 7 and 8), or nothing.
    [[nodiscard]] std::optional<Assignment> next_start() const {
        if (finished())
            return std::nullopt;
        auto need = needed();
        auto ach = achievable();
        auto rd = ready();
        for (int waive = 0; waive < 2; ++waive) {
            if (waive == 1)
                for (ActorId a = 0; a < job_.actor_count(); ++a)
                    if (busy_[a] != no_node)
                        return std::nullopt;
            for (NodeId x : rd) {
                if (!resources_free(x))
                    continue;
                for (ActorId a = 0; a < job_.actor_count(); ++a) {
                    if (busy_[a] != no_node ||
                        !can_take(job_, graph_->nodes[x].origin, a, scenario_))
                        continue;
                    if (waive == 0 && job_.actor(a).kind == ActorKind::human &&
                        (!level_rule(x, a, need, ach) || held_by_team(x, a, need, ach)))
                        continue;
                    return Assignment{x, a};
                }
            }
        }
        return std::nullopt;
    }

    [[nodiscard]] bool finished() const {
        for (NodeId g : goals_)
            if (status_[g] != Status::done)
                return false;
        return true;
    }

    // -------------------------------------------------------- transitions

    /// x starts on a (section 8): decides the choices it is exclusive to, when
    /// the alternative is achievable or none is, then abandons what is of no use.
    void start(NodeId x, ActorId a) {
        auto ach = achievable(); // x running is as achievable as x pending
        status_[x] = Status::running;
        actor_[x] = a;
        busy_[a] = x;
        for (ResourceId r : job_.resources(graph_->nodes[x].origin))
            holder_[r] = x;
        const Graph& g = *graph_;
        for (std::uint32_t c = 0; c < g.choices.size(); ++c) {
            const auto& cp = g.choices[c];
            if (cp.owner == no_node || decision_[c] >= 0)
                continue;
            const auto& e = exclusive_[c];
            for (std::size_t i = 0; i < e.sets.size(); ++i) {
                if (!e.sets[i].count(x))
                    continue;
                bool some = false;
                for (auto root : cp.alternatives)
                    some = some || alt_achievable(root, ach);
                if (alt_achievable(cp.alternatives[i], ach) || !some) {
                    decision_[c] = static_cast<int>(i);
                    decided_by_start = true;
                } else {
                    start_kept_open = true;
                }
            }
        }
        abandon();
    }

    /// t succeeded (section 8): the undecided choices in the formulas of its pending
    /// dependents are decided by satisfaction, for the lowest-numbered alternative
    /// that holds; a task that ran while not achievable re-derives everything.
    void succeeded(NodeId x) {
        bool was_achievable = achievable()[x];
        release(x);
        status_[x] = Status::done;
        if (!was_achievable) {
            normalize();
            abandon();
            return;
        }
        const Graph& g = *graph_;
        for (NodeId d = 0; d < g.nodes.size(); ++d) {
            if (status_[d] != Status::pending)
                continue;
            bool names = false;
            for_each_ref(g.formula(d), [&](TaskId u) { names = names || u == x; });
            if (!names)
                continue;
            FormulaView f = g.formula(d);
            for (std::uint32_t k = 0; k < f.size(); ++k) {
                std::uint32_t at = g.nodes[d].formula + k;
                if (g.formulas[at].kind() != FormulaNode::Kind::any)
                    continue;
                std::uint32_t c = g.choice_at[at];
                if (decision_[c] >= 0)
                    continue;
                const auto& cp = g.choices[c];
                for (std::size_t i = 0; i < cp.alternatives.size(); ++i)
                    if (holds_on_done(FormulaView(&g.formulas[cp.alternatives[i]]))) {
                        decision_[c] = static_cast<int>(i);
                        break;
                    }
            }
        }
        abandon();
    }

    /// A failure (section 9). `after` is the core's state after the event: the
    /// oracle takes the new graph's structure from it and checks the surgery.
    void failed(NodeId x, FailureKind kind, bool lost, const State& after) {
        fail(x, kind, lost, after);
        normalize();
        abandon();
    }

    void lost(ActorId a, const State& after) {
        scenario_.present[a] = false;
        if (NodeId x = busy_[a]; x != no_node)
            fail(x, FailureKind::restorable, true, after);
        normalize();
        abandon();
    }

    void joined(ActorId a) {
        scenario_.present[a] = true;
        normalize();
        abandon();
    }

    void level_changed(ActorId h, int level) {
        scenario_.level[h] = level;
        normalize();
        abandon();
    }

    /// Whatever the core did, apply the same event here (after it applied it).
    void observe(const Event& e, const State& after) {
        auto node = [&](const std::string& name) {
            auto n = find_node(after, name);
            RC_ASSERT(n.has_value());
            return *n;
        };
        if (auto* s = std::get_if<Succeeded>(&e))
            succeeded(node(s->task));
        else if (auto* f = std::get_if<Failed>(&e))
            failed(node(f->task), f->kind, false, after);
        else if (auto* l = std::get_if<ActorLost>(&e))
            lost(*job_.find_actor(l->actor), after);
        else if (auto* j = std::get_if<ActorJoined>(&e))
            joined(*job_.find_actor(j->actor));
        else if (auto* lc = std::get_if<LevelChanged>(&e))
            level_changed(*job_.find_actor(lc->human), lc->level);
    }

    /// The core agrees with the oracle: statuses, actors, decisions, Needed,
    /// achievable, ready (in scan order), the scan order, goals, failure count,
    /// retries counted.
    void agree(const State& s) const {
        const Graph& g = *graph_;
        RC_ASSERT(s.node_count() == g.nodes.size());
        for (NodeId x = 0; x < g.nodes.size(); ++x) {
            RC_ASSERT(s.status(x) == status_[x]);
            if (status_[x] == Status::running)
                RC_ASSERT(s.run(x).actor == actor_[x]);
            RC_ASSERT(static_cast<int>(s.run(x).failures) == retried_[x]);
        }
        for (std::uint32_t c = 0; c < g.choices.size(); ++c)
            if (g.choices[c].owner != no_node)
                RC_ASSERT(s.decision(c).alternative == decision_[c]);
        RC_ASSERT(needed_tasks(s) == needed());
        RC_ASSERT(achievable_tasks(s) == achievable());
        RC_ASSERT(ready_tasks(s) == ready());
        RC_ASSERT(hrcplan::scan_order(s) == scan_order());
        RC_ASSERT(std::vector<NodeId>(hrcplan::goals(s).begin(), hrcplan::goals(s).end()) ==
                  goals_);
        RC_ASSERT(s.failures() == failures_);
        RC_ASSERT(hrcplan::finished(s) == finished());
        for (ActorId a = 0; a < job_.actor_count(); ++a) {
            RC_ASSERT(s.scenario().present[a] == scenario_.present[a]);
            RC_ASSERT(s.busy_with(a) == busy_[a]);
        }
        for (ResourceId r = 0; r < job_.resource_count(); ++r)
            RC_ASSERT(s.holder(r) == holder_[r]);
    }

    /// Interesting things the run met, for coverage.
    bool reopened = false;  ///< a decided choice became undecided again
    bool corrected = false; ///< a correct path was inserted
    bool none_achievable =
        false; ///< an undecided choice of a pending owner had no achievable alternative
    bool decided_by_start = false; ///< a start decided a choice
    bool start_kept_open =
        false; ///< a start in E(o,i) left o open: psi_i unachievable, another achievable
    bool satisfied_on_completion = false;

  private:
    /// Exclusive sets and equivalents, recomputed from the graph's formulas.
    void grow() {
        const Graph& g = *graph_;
        exclusive_.clear();
        for (const auto& cp : g.choices)
            exclusive_.push_back(cp.owner == no_node ? reference::Exclusive{}
                                                     : reference::exclusive(g, cp));
        equivalents_.assign(g.nodes.size(), {});
        for (std::uint32_t c = 0; c < g.choices.size(); ++c) {
            const auto& e = exclusive_[c];
            for (std::size_t i = 0; i < e.sets.size(); ++i)
                for (NodeId x : e.sets[i])
                    for (std::size_t j = 0; j < e.sets.size(); ++j)
                        if (j != i)
                            equivalents_[x].insert(e.entries[j].begin(), e.entries[j].end());
        }
        status_.resize(g.nodes.size(), Status::pending);
        actor_.resize(g.nodes.size(), no_actor);
        retried_.resize(g.nodes.size(), 0);
        restores_.resize(g.nodes.size(), 0);
        corrections_.resize(g.nodes.size(), 0);
        serves_.resize(g.nodes.size(), no_node);
        decision_.resize(g.choices.size(), -1);
    }

    void release(NodeId x) {
        if (actor_[x] != no_actor)
            busy_[actor_[x]] = no_node;
        actor_[x] = no_actor;
        for (ResourceId r : job_.resources(graph_->nodes[x].origin))
            if (holder_[r] == x)
                holder_[r] = no_node;
    }

    /// Normalization (section 4), in rounds until nothing changes.
    void normalize() {
        const Graph& g = *graph_;
        for (bool changed = true; changed;) {
            changed = false;
            auto ach = achievable();
            for (std::uint32_t c = 0; c < g.choices.size(); ++c) {
                const auto& cp = g.choices[c];
                if (cp.owner == no_node || status_[cp.owner] != Status::pending)
                    continue;
                bool some = false;
                for (auto root : cp.alternatives)
                    some = some || alt_achievable(root, ach);
                if (!some && decision_[c] < 0)
                    none_achievable = true;
                if (decision_[c] < 0) {
                    for (std::size_t i = 0; i < cp.alternatives.size(); ++i)
                        if (holds_on_done(FormulaView(&g.formulas[cp.alternatives[i]]))) {
                            decision_[c] = static_cast<int>(i);
                            changed = true;
                            break;
                        }
                } else if (!alt_achievable(cp.alternatives[decision_[c]], ach) && some) {
                    decision_[c] = -1;
                    reopened = true;
                    changed = true;
                }
            }
        }
    }

    /// A running task is of use while it is a goal, or a pending needed task names
    /// it where Needed propagates (section 10).
    void abandon() {
        for (ActorId a = 0; a < job_.actor_count(); ++a) {
            NodeId x = busy_[a];
            if (x == no_node)
                continue;
            if (std::find(goals_.begin(), goals_.end(), x) != goals_.end())
                continue;
            auto need = needed();
            auto ach = achievable();
            bool of_use = false;
            for (NodeId d = 0; d < graph_->nodes.size() && !of_use; ++d) {
                if (status_[d] != Status::pending || !need[d])
                    continue;
                std::vector<NodeId> out;
                named(graph_->formula(d), ach, out);
                of_use = std::find(out.begin(), out.end(), x) != out.end();
            }
            if (of_use)
                continue;
            release(x);
            status_[x] = Status::pending;
        }
    }

    /// The tasks of a block that no task of the block names.
    std::vector<TaskId> exits_of(BlockId b) const {
        const Block& blk = job_.block(b);
        std::vector<TaskId> out;
        for (TaskId t = blk.first; t < blk.first + blk.count; ++t) {
            bool named_in_block = false;
            for (TaskId u = blk.first; u < blk.first + blk.count; ++u)
                for_each_ref(job_.precedence(u),
                             [&](TaskId w) { named_in_block = named_in_block || w == t; });
            if (!named_in_block)
                out.push_back(t);
        }
        return out;
    }

    /// The copies the core appended for x, checked: one per task of block b, named
    /// `x.<kind><k>.<id>`, of the block's tasks in order. Returns the copy of each
    /// exit.
    std::vector<NodeId> adopt(NodeId x, BlockId b, int k, const State& after) {
        const Graph& ng = hrcplan::detail::graph_of(after);
        const Block& blk = job_.block(b);
        std::size_t first = graph_->nodes.size();
        RC_ASSERT(ng.nodes.size() == first + blk.count);
        std::string prefix = graph_->nodes[x].name + "." + std::string(to_string(blk.kind)) +
                             std::to_string(k) + ".";
        for (std::uint32_t i = 0; i < blk.count; ++i) {
            RC_ASSERT(ng.nodes[first + i].origin == blk.first + i);
            RC_ASSERT(ng.nodes[first + i].name == prefix + std::string(job_.id(blk.first + i)));
        }
        std::vector<NodeId> exits;
        for (TaskId t : exits_of(b))
            exits.push_back(static_cast<NodeId>(first + (t - blk.first)));
        auto old = graph_;
        graph_ = std::make_shared<Graph>(ng);
        grow();
        for (std::uint32_t i = 0; i < blk.count; ++i)
            serves_[first + i] = x;
        (void)old;
        return exits;
    }

    std::set<NodeId> refs(FormulaView f) const {
        std::set<NodeId> out;
        for_each_ref(f, [&](TaskId u) { out.insert(u); });
        return out;
    }

    void fail(NodeId x, FailureKind kind, bool lost, const State& after) {
        release(x);
        ++failures_;
        TaskId o = graph_->nodes[x].origin;
        bool within = failures_ <= max_failures_;
        if (within && kind == FailureKind::restorable && (lost || retried_[x] < job_.retries(o))) {
            if (!lost)
                ++retried_[x];
            status_[x] = Status::pending;
            if (BlockId b = job_.restore_block(o); b != no_block) {
                auto exits = adopt(x, b, ++restores_[x], after);
                // the copy's entries get true, x waits for every exit of the copy
                std::set<NodeId> xs = refs(graph_->formula(x));
                for (NodeId e : exits)
                    RC_ASSERT(xs.count(e) == 1u);
                RC_ASSERT(!holds_on_done(graph_->formula(x)));
                for (NodeId c = static_cast<NodeId>(status_.size() - job_.block(b).count);
                     c < status_.size(); ++c)
                    if (job_.precedence(graph_->nodes[c].origin).kind() == FormulaView::Kind::truth)
                        RC_ASSERT(graph_->formula(c).kind() == FormulaView::Kind::truth);
            }
            return;
        }
        status_[x] = Status::failed;
        BlockId b = job_.correct_block(o);
        if (!within || b == no_block)
            return;
        std::size_t old_choices = decision_.size();
        std::vector<NodeId> users;
        for (NodeId d = 0; d < graph_->nodes.size(); ++d)
            if (refs(graph_->formula(d)).count(x))
                users.push_back(d);
        auto exits = adopt(x, b, ++corrections_[x], after);
        corrected = true;
        std::set<NodeId> exit_set(exits.begin(), exits.end());
        const Graph& g = *graph_;
        // every reference to x in a user is now `x | exits`, a new choice decided
        // for the correction
        for (std::uint32_t c = static_cast<std::uint32_t>(old_choices); c < g.choices.size(); ++c) {
            const auto& cp = g.choices[c];
            if (cp.corrects != x)
                continue;
            RC_ASSERT(cp.alternatives.size() == 2u);
            int fix = -1;
            for (int i = 0; i < 2; ++i) {
                FormulaView alt(&g.formulas[cp.alternatives[static_cast<std::size_t>(i)]]);
                if (alt.kind() == FormulaView::Kind::ref && alt.task() == x)
                    continue;
                RC_ASSERT(refs(alt) == exit_set);
                fix = i;
            }
            RC_ASSERT(fix >= 0);
            decision_[c] = fix;
        }
        for (NodeId u : users) {
            // x now occurs only inside a correction choice
            FormulaView f = g.formula(u);
            std::function<void(FormulaView, bool)> walk = [&](FormulaView v, bool inside) {
                if (v.kind() == FormulaView::Kind::ref) {
                    if (v.task() == x)
                        RC_ASSERT(inside);
                    return;
                }
                bool corr = v.kind() == FormulaView::Kind::any &&
                            g.choices[g.choice_at[g.offset(v)]].corrects == x;
                for (FormulaView op : v)
                    walk(op, corr);
            };
            walk(f, false);
        }
        // the copy's entries start from x's formula: they wait for what x waited for
        for (NodeId c = static_cast<NodeId>(status_.size() - job_.block(b).count);
             c < status_.size(); ++c)
            if (job_.precedence(graph_->nodes[c].origin).kind() == FormulaView::Kind::truth)
                RC_ASSERT(graph_->formula(c).kind() == graph_->formula(x).kind());
        if (auto it = std::find(goals_.begin(), goals_.end(), x); it != goals_.end()) {
            goals_.erase(it);
            goals_.insert(goals_.end(), exits.begin(), exits.end());
        }
    }

    Job job_;
    Scenario scenario_;
    int max_failures_;
    std::shared_ptr<Graph> graph_;
    std::vector<NodeId> goals_;
    std::vector<Status> status_;
    std::vector<ActorId> actor_;
    std::vector<int> retried_, restores_, corrections_;
    std::vector<NodeId> serves_;
    std::vector<int> decision_;
    std::vector<reference::Exclusive> exclusive_;
    std::vector<std::set<NodeId>> equivalents_;
    std::vector<NodeId> busy_, holder_;
    int failures_ = 0;
};

} // namespace hrcplan::oracle
