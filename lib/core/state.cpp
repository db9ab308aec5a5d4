// The state value's own definitions, and the public queries on it.
#include "transition.hpp"

#include <algorithm>
#include <unordered_set>

namespace hrcplan {

using namespace internal;

std::string_view to_string(Status s) noexcept {
    switch (s) {
    case Status::pending:
        return "pending";
    case Status::running:
        return "running";
    case Status::done:
        return "done";
    case Status::failed:
        return "failed";
    }
    return "pending";
}

std::string_view to_string(FailureKind k) noexcept {
    return k == FailureKind::restorable ? "restorable" : "non_restorable";
}

std::string describe(const Event& e) {
    struct {
        std::string operator()(const Succeeded& x) const { return "succeeded(" + x.task + ")"; }
        std::string operator()(const Failed& x) const {
            return "failed(" + x.task + ", " + std::string(to_string(x.kind)) + ")";
        }
        std::string operator()(const ActorLost& x) const { return "actor_lost(" + x.actor + ")"; }
        std::string operator()(const ActorJoined& x) const {
            return "actor_joined(" + x.actor + ")";
        }
        std::string operator()(const LevelChanged& x) const {
            return "level_changed(" + x.human + ", " + std::to_string(x.level) + ")";
        }
    } v;
    return std::visit(v, e);
}

const detail::Graph& detail::graph_of(const State& s) noexcept {
    return *s.graph_;
}

std::size_t State::node_count() const noexcept {
    return graph_->nodes.size();
}

std::size_t State::memory_bytes(std::unordered_set<const void*>& seen) const {
    std::size_t bytes = sizeof(State) + actor_task_.capacity() * sizeof(NodeId);
    bytes += tasks_.unshared_bytes(seen) + resource_holder_.unshared_bytes(seen) +
             decisions_.unshared_bytes(seen);
    if (seen.insert(scenario_.get()).second)
        bytes += sizeof(Scenario) + scenario_->level.capacity() * sizeof(int) +
                 scenario_->present.capacity() / 8;
    if (seen.insert(ready_.get()).second)
        bytes += ready_->capacity() * sizeof(NodeId);
    if (seen.insert(achievable_.get()).second)
        bytes += achievable_->capacity() / 8;
    if (seen.insert(graph_.get()).second) {
        const auto& g = *graph_;
        bytes += g.nodes.capacity() * sizeof(detail::GraphNode) +
                 g.formulas.capacity() * sizeof(FormulaNode) + g.choice_at.capacity() * 4 +
                 g.order.capacity() * 4 * 4 + g.dependents.capacity() * 4 +
                 g.choices.capacity() * sizeof(detail::ChoicePoint);
        for (const auto& n : g.nodes)
            bytes += n.name.capacity() > 15 ? n.name.capacity() : 0;
        bytes += (g.exclusive_off.capacity() + g.equivalents_off.capacity() +
                  g.equivalents_of_nodes.capacity()) *
                     4 +
                 g.exclusive_of_nodes.capacity() * 8;
        bytes += g.by_name.size() * 48;
    }
    return bytes;
}

namespace {
bool same_graph(const detail::Graph& a, const detail::Graph& b) {
    if (&a == &b)
        return true;
    if (a.nodes.size() != b.nodes.size() || a.choices.size() != b.choices.size() ||
        a.order != b.order)
        return false;
    for (NodeId x = 0; x < a.nodes.size(); ++x) {
        FormulaView fa = a.formula(x), fb = b.formula(x);
        if (a.nodes[x].name != b.nodes[x].name || a.nodes[x].origin != b.nodes[x].origin ||
            fa.size() != fb.size() || !std::equal(fa.data(), fa.data() + fa.size(), fb.data()))
            return false;
    }
    return true;
}
} // namespace

bool operator==(const State& a, const State& b) {
    return a.job_ == b.job_ && same_graph(*a.graph_, *b.graph_) && *a.scenario_ == *b.scenario_ &&
           a.tasks_ == b.tasks_ && a.actor_task_ == b.actor_task_ &&
           a.resource_holder_ == b.resource_holder_ && a.decisions_ == b.decisions_ &&
           a.failures_ == b.failures_ && a.loss_failures_ == b.loss_failures_;
}

bool finished(const State& s) {
    for (NodeId goal : graph_of(s).goals)
        if (s.status(goal) != Status::done)
            return false;
    return true;
}

bool final_achievable(const State& s) {
    for (NodeId goal : graph_of(s).goals)
        if (!Derived::achievable(s)[goal])
            return false;
    return true;
}

std::span<const NodeId> goals(const State& s) {
    return graph_of(s).goals;
}

std::vector<bool> needed_tasks(const State& s) {
    std::vector<bool> out(s.node_count());
    for (NodeId x = 0; x < s.node_count(); ++x)
        out[x] = Derived::needed(s, x);
    return out;
}
std::vector<bool> achievable_tasks(const State& s) {
    return Derived::achievable(s);
}
bool is_achievable(const State& s, NodeId x) {
    return Derived::achievable(s)[x];
}
const std::vector<NodeId>& ready_tasks(const State& s) {
    return Derived::ready(s);
}

bool is_needed(const State& s, NodeId x) {
    return Derived::needed(s, x);
}

bool discarded(const State& s, NodeId x) {
    return s.status(x) == Status::pending && !Derived::needed(s, x);
}

std::optional<ActorId> startable(const State& s, NodeId x) {
    if (auto a = pick_actor(s, x))
        return a;
    auto next = next_start(s); // the level rule waived when the cell would stop
    if (next && next->task == x)
        return next->actor;
    return std::nullopt;
}

std::string_view node_name(const State& s, NodeId x) {
    return graph_of(s).nodes.at(x).name;
}

std::optional<NodeId> find_node(const State& s, std::string_view name) {
    return lookup(s, name);
}

TaskId origin(const State& s, NodeId x) {
    return graph_of(s).nodes.at(x).origin;
}

const std::vector<NodeId>& scan_order(const State& s) {
    return graph_of(s).order;
}

namespace detail {
std::optional<std::pair<NodeId, ActorId>> better_suited_human(const State& s, NodeId x, ActorId a) {
    return better_suited(s, x, a);
}
} // namespace detail

} // namespace hrcplan
