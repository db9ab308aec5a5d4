// The transitions of the online scheduler: start, schedule, observe.
#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>

#include <algorithm>
#include <queue>
#include <unordered_set>

namespace hrcplan {

// Write access to a State for the transitions in this file: they build a new
// state from a copy of the old one, never touching the argument.
struct StateAccess {
    static Job& job(State& s) { return s.job_; }
    static std::shared_ptr<const detail::Graph>& graph(State& s) { return s.graph_; }
    static void set_scenario(State& s, Scenario sc) { s.scenario_ = std::make_shared<const Scenario>(std::move(sc)); }
    /// Copy on write: states share their scenario until one changes it.
    static Scenario& scenario(State& s) {
        auto fresh = std::make_shared<Scenario>(*s.scenario_);
        Scenario& ref = *fresh;
        s.scenario_ = std::move(fresh);
        return ref;
    }
    static PersistentVector<TaskRun>& tasks(State& s) { return s.tasks_; }
    static std::vector<NodeId>& actor_task(State& s) { return s.actor_task_; }
    static PersistentVector<NodeId>& holders(State& s) { return s.resource_holder_; }
    static PersistentVector<Decision>& decisions(State& s) { return s.decisions_; }
    static int& failures(State& s) { return s.failures_; }
    static int& loss_failures(State& s) { return s.loss_failures_; }
    static void bound_stopped(State& s) { s.bound_stopped_ = true; }
    static StartOptions& options(State& s) { return s.options_; }
    static std::uint64_t& step(State& s) { return s.step_; }
    static std::shared_ptr<const std::vector<bool>>& achievable(State& s) { return s.achievable_; }
    static void set_needed(State& s, NodeId x, bool v) {
        TaskRun r = s.tasks_[x];
        r.needed = v ? 1 : 0;
        s.tasks_ = s.tasks_.set(x, r);
    }
    static std::shared_ptr<const std::vector<NodeId>>& ready(State& s) { return s.ready_; }
    // the transition's discard candidates: reset when a transition begins, then
    // appended to (the vector is this state's own until the transition ends)
    static void new_transition(State& s) {
        s.bound_stopped_ = false;
        s.candidates_.reset();
        s.abandoned_.reset();
    }
    static void stamp_abandoned(State& s, std::size_t from, std::size_t starts) {
        if (s.abandoned_)
            for (std::size_t i = from; i < s.abandoned_->size(); ++i)
                (*s.abandoned_)[i].after_starts = static_cast<std::uint32_t>(starts);
    }
    static void abandoned(State& s, Abandonment a) {
        if (!s.abandoned_)
            s.abandoned_ = std::make_shared<std::vector<Abandonment>>();
        s.abandoned_->push_back(a);
    }
    static void candidate(State& s, NodeId x) {
        if (!s.candidates_)
            s.candidates_ = std::make_shared<std::vector<NodeId>>();
        s.candidates_->push_back(x);
    }
    static const std::vector<bool>& ach(const State& s) { return *s.achievable_; }
    static bool need(const State& s, NodeId x) { return s.tasks_[x].needed != 0; }
    static const std::vector<NodeId>& ready_of(const State& s) { return *s.ready_; }
};

using A = StateAccess;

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
        std::string operator()(const ActorJoined& x) const { return "actor_joined(" + x.actor + ")"; }
        std::string operator()(const LevelChanged& x) const {
            return "level_changed(" + x.human + ", " + std::to_string(x.level) + ")";
        }
    } v;
    return std::visit(v, e);
}

std::size_t State::node_count() const noexcept { return graph_->nodes.size(); }

std::size_t State::memory_bytes(std::unordered_set<const void*>& seen) const {
    std::size_t bytes = sizeof(State) + actor_task_.capacity() * sizeof(NodeId);
    bytes += tasks_.unshared_bytes(seen) + resource_holder_.unshared_bytes(seen) + decisions_.unshared_bytes(seen);
    if (seen.insert(scenario_.get()).second)
        bytes += sizeof(Scenario) + scenario_->level.capacity() * sizeof(int) + scenario_->present.capacity() / 8;
    if (seen.insert(ready_.get()).second)
        bytes += ready_->capacity() * sizeof(NodeId);
    if (seen.insert(achievable_.get()).second)
        bytes += achievable_->capacity() / 8;
    if (seen.insert(graph_.get()).second) {
        const auto& g = *graph_;
        bytes += g.nodes.capacity() * sizeof(detail::GraphNode) + g.formulas.capacity() * sizeof(FormulaNode) +
                 g.choice_at.capacity() * 4 + g.order.capacity() * 4 * 4 + g.dependents.capacity() * 4 +
                 g.choices.capacity() * sizeof(detail::ChoicePoint);
        for (const auto& n : g.nodes)
            bytes += n.name.capacity() > 15 ? n.name.capacity() : 0;
        bytes += (g.exclusive_off.capacity() + g.equivalents_off.capacity() + g.equivalents_of_nodes.capacity()) * 4 +
                 g.exclusive_of_nodes.capacity() * 8;
        bytes += g.by_name.size() * 48;
    }
    return bytes;
}

namespace {
bool same_graph(const detail::Graph& a, const detail::Graph& b) {
    if (&a == &b)
        return true;
    if (a.nodes.size() != b.nodes.size() || a.choices.size() != b.choices.size() || a.order != b.order)
        return false;
    for (NodeId x = 0; x < a.nodes.size(); ++x) {
        FormulaView fa = a.formula(x), fb = b.formula(x);
        if (a.nodes[x].name != b.nodes[x].name || a.nodes[x].origin != b.nodes[x].origin || fa.size() != fb.size() ||
            !std::equal(fa.data(), fa.data() + fa.size(), fb.data()))
            return false;
    }
    return true;
}
} // namespace

bool operator==(const State& a, const State& b) {
    return a.job_ == b.job_ && same_graph(*a.graph_, *b.graph_) &&
           *a.scenario_ == *b.scenario_ && a.tasks_ == b.tasks_ && a.actor_task_ == b.actor_task_ &&
           a.resource_holder_ == b.resource_holder_ && a.decisions_ == b.decisions_ && a.failures_ == b.failures_ &&
           a.loss_failures_ == b.loss_failures_;
}

namespace {

const detail::Graph& graph_of(const State& s) { return s.graph(); }

bool done(const State& s, NodeId n) { return s.status(n) == Status::done; }

bool holds_on_done(const State& s, FormulaView f) {
    return evaluate(f, [&](TaskId u) { return done(s, u); });
}

std::vector<bool> compute_achievable(const State& s) {
    const auto& g = graph_of(s);
    std::vector<bool> ok(g.nodes.size(), false);
    for (NodeId x : g.topo) {
        Status st = s.status(x);
        if (st == Status::done)
            ok[x] = true;
        else if (st == Status::failed)
            ok[x] = false;
        else
            ok[x] = admissible(s.job(), g.nodes[x].origin, s.scenario()) &&
                    evaluate(g.formula(x), [&](TaskId u) { return bool(ok[u]); });
    }
    return ok;
}

// Needed (SEMANTICS.md 4), with one decision of ours: an undecided `|` makes
// needed its achievable alternatives only (every one when none is), so that no
// work starts on a path the scenario cannot finish while another path can.
void mark_needed(const State& s, FormulaView f, const std::vector<bool>& ach, std::vector<bool>& need,
                 std::vector<NodeId>& stack) {
    const auto& g = graph_of(s);
    switch (f.kind()) {
    case FormulaView::Kind::truth:
        return;
    case FormulaView::Kind::ref:
        if (s.status(f.task()) == Status::pending && !need[f.task()]) {
            need[f.task()] = true;
            stack.push_back(f.task());
        }
        return;
    case FormulaView::Kind::all:
        for (FormulaView op : f)
            mark_needed(s, op, ach, need, stack);
        return;
    case FormulaView::Kind::any: {
        const Decision& d = s.decision(g.choice_at[g.offset(f)]);
        auto achievable = [&](FormulaView op) { return evaluate(op, [&](TaskId u) { return bool(ach[u]); }); };
        bool some_achievable = false;
        if (d.alternative < 0)
            for (FormulaView op : f)
                some_achievable = some_achievable || achievable(op);
        std::int32_t i = 0;
        for (FormulaView op : f) {
            if (d.alternative == i || (d.alternative < 0 && (!some_achievable || achievable(op))))
                mark_needed(s, op, ach, need, stack);
            ++i;
        }
        return;
    }
    }
}

std::vector<bool> compute_needed(const State& s, const std::vector<bool>& ach) {
    const auto& g = graph_of(s);
    std::vector<bool> need(g.nodes.size(), false);
    std::vector<NodeId> stack;
    for (NodeId goal : g.goals)
        if (s.status(goal) == Status::pending && !need[goal]) {
            need[goal] = true;
            stack.push_back(goal);
        }
    while (!stack.empty()) {
        NodeId d = stack.back();
        stack.pop_back();
        mark_needed(s, g.formula(d), ach, need, stack);
    }
    return need;
}


// The level rule (paper Algorithm 2, with SEMANTICS.md's departure): no needed,
// achievable human equivalent e with T.level < e.level <= L.
bool level_rule(const State& s, NodeId x, int level) {
    const auto& g = graph_of(s);
    const Job& job = s.job();
    int own = job.level(g.nodes[x].origin);
    for (NodeId e : g.equivalents(x)) {
        TaskId eo = g.nodes[e].origin;
        if (!job.is_human_task(eo) || !A::need(s, e) || !A::ach(s)[e])
            continue;
        int el = job.level(eo);
        if (own < el && el <= level)
            return false;
    }
    return true;
}

bool resources_free(const State& s, NodeId x) {
    for (ResourceId r : s.job().resources(graph_of(s).nodes[x].origin))
        if (s.holder(r) != no_node)
            return false;
    return true;
}

// The level rule across a team (SEMANTICS.md 4): human a may not start x while
// a needed, achievable, ready equivalent e of a higher level could start now on
// another free human b that the paper's rule lets take it. With one human this
// never applies, and the rule is exactly Algorithm 2.
std::optional<std::pair<NodeId, ActorId>> better_suited(const State& s, NodeId x, ActorId a) {
    const auto& g = graph_of(s);
    const Job& job = s.job();
    int own = job.level(g.nodes[x].origin);
    for (NodeId e : g.equivalents(x)) {
        TaskId eo = g.nodes[e].origin;
        if (!job.is_human_task(eo) || job.level(eo) <= own || s.status(e) != Status::pending || !A::need(s, e) ||
            !A::ach(s)[e] || !holds_on_done(s, g.formula(e)) || !resources_free(s, e))
            continue;
        for (ActorId b = 0; b < job.actor_count(); ++b)
            if (b != a && job.actor(b).kind == ActorKind::human && s.busy_with(b) == no_node &&
                can_take(job, eo, b, s.scenario()) && level_rule(s, e, s.scenario().level[b]))
                return std::pair{e, b};
    }
    return std::nullopt;
}

std::optional<ActorId> pick_actor(const State& s, NodeId x, bool waive_level_rule = false) {
    const auto& g = graph_of(s);
    const Job& job = s.job();
    if (s.status(x) != Status::pending || !A::need(s, x) || !holds_on_done(s, g.formula(x)))
        return std::nullopt;
    TaskId o = g.nodes[x].origin;
    for (ResourceId r : job.resources(o))
        if (s.holder(r) != no_node)
            return std::nullopt;
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        if (s.busy_with(a) != no_node || !can_take(job, o, a, s.scenario()))
            continue;
        if (!waive_level_rule && job.actor(a).kind == ActorKind::human &&
            (!level_rule(s, x, s.scenario().level[a]) || better_suited(s, x, a)))
            continue;
        return a;
    }
    return std::nullopt;
}

// ------------------------------------------------------ derived data, kept

// Everything derived, from scratch: O(n). For the rare events.
void refresh(State& s) {
    const auto& g = graph_of(s);
    std::vector<bool> ach = compute_achievable(s);
    std::vector<bool> need = compute_needed(s, ach);
    std::vector<NodeId> ready;
    for (NodeId x : g.order)
        if (s.status(x) == Status::pending && need[x] && holds_on_done(s, g.formula(x)))
            ready.push_back(x);
    A::achievable(s) = std::make_shared<const std::vector<bool>>(std::move(ach));
    std::vector<TaskRun> tasks = A::tasks(s).to_vector();
    for (NodeId x = 0; x < tasks.size(); ++x) {
        tasks[x].needed = need[x] ? 1 : 0;
        if (tasks[x].status == Status::pending && !need[x])
            A::candidate(s, x); // O(n) here anyway: every discarded task
    }
    A::tasks(s) = PersistentVector<TaskRun>(tasks);
    A::ready(s) = std::make_shared<const std::vector<NodeId>>(std::move(ready));
}

// Does u stand where Needed propagates in f (under `&`, the chosen alternative,
// or an achievable alternative of an undecided `|`)?
bool in_needed_position(const State& s, FormulaView f, NodeId u) {
    const auto& g = graph_of(s);
    switch (f.kind()) {
    case FormulaView::Kind::truth:
        return false;
    case FormulaView::Kind::ref:
        return f.task() == u;
    case FormulaView::Kind::all:
        for (FormulaView op : f)
            if (in_needed_position(s, op, u))
                return true;
        return false;
    case FormulaView::Kind::any: {
        const Decision& d = s.decision(g.choice_at[g.offset(f)]);
        const auto& ach = A::ach(s);
        auto achievable = [&](FormulaView op) { return evaluate(op, [&](TaskId w) { return bool(ach[w]); }); };
        bool some = false;
        if (d.alternative < 0)
            for (FormulaView op : f)
                some = some || achievable(op);
        std::int32_t i = 0;
        for (FormulaView op : f) {
            if ((d.alternative == i || (d.alternative < 0 && (!some || achievable(op)))) &&
                in_needed_position(s, op, u))
                return true;
            ++i;
        }
        return false;
    }
    }
    return false;
}

bool is_goal(const detail::Graph& g, NodeId u) {
    return std::find(g.goals.begin(), g.goals.end(), u) != g.goals.end();
}

// A pending or running task is of use while it is a goal, or a pending needed
// task names it where Needed propagates.
bool has_needed_source(const State& s, NodeId u) {
    const auto& g = graph_of(s);
    if (is_goal(g, u))
        return true;
    for (NodeId d : g.dependents_of(u))
        if (s.status(d) == Status::pending && A::need(s, d) && in_needed_position(s, g.formula(d), u))
            return true;
    return false;
}

// A set of nodes that is usually tiny: a vector, and a hash set once it grows.
class NodeSet {
public:
    bool insert(NodeId x) {
        if (big_.empty()) {
            if (std::find(small_.begin(), small_.end(), x) != small_.end())
                return false;
            small_.push_back(x);
            if (small_.size() > 32)
                big_.insert(small_.begin(), small_.end());
            return true;
        }
        return big_.insert(x).second;
    }
    [[nodiscard]] bool contains(NodeId x) const {
        return big_.empty() ? std::find(small_.begin(), small_.end(), x) != small_.end() : big_.count(x) != 0;
    }
    [[nodiscard]] bool empty() const { return small_.empty(); }

private:
    std::vector<NodeId> small_;
    std::unordered_set<NodeId> big_;
};

// Needed only shrinks on a start or a completion: re-check the candidates, and
// what they name, dependents before dependencies (decreasing topological rank), so
// that each task is looked at once with its dependents already settled.
void recheck(State& s, const std::vector<NodeId>& candidates) {
    const auto& g = graph_of(s);
    std::priority_queue<std::pair<std::uint32_t, NodeId>> queue;
    NodeSet queued;
    auto push = [&](NodeId u) {
        if (s.status(u) == Status::pending && A::need(s, u) && queued.insert(u))
            queue.emplace(g.rank[u], u);
    };
    for (NodeId u : candidates)
        push(u);
    NodeSet dropped;
    while (!queue.empty()) {
        NodeId u = queue.top().second;
        queue.pop();
        if (has_needed_source(s, u))
            continue;
        A::set_needed(s, u, false);
        A::candidate(s, u);
        dropped.insert(u);
        for_each_ref(g.formula(u), push);
    }
    if (dropped.empty())
        return;
    std::vector<NodeId> ready;
    for (NodeId x : A::ready_of(s))
        if (!dropped.contains(x))
            ready.push_back(x);
    A::ready(s) = std::make_shared<const std::vector<NodeId>>(std::move(ready));
}

void release(State& s, NodeId x);

// SEMANTICS.md 4: a running task of no more use is abandoned: its actor and
// resources are freed and it is pending (discarded) again. Running tasks
// propagate no Needed, so nothing else changes. O(actors x dependents).
void abandon_unused(State& s) {
    for (ActorId a = 0; a < s.job().actor_count(); ++a) {
        NodeId x = s.busy_with(a);
        if (x == no_node || has_needed_source(s, x))
            continue;
        release(s, x);
        TaskRun run = s.run(x);
        run.status = Status::pending;
        run.actor = no_actor;
        run.needed = 0;
        if (run.abandons < 255)
            ++run.abandons;
        A::tasks(s) = A::tasks(s).set(x, run);
        A::abandoned(s, Abandonment{x, a});
        A::candidate(s, x); // discarded now
    }
}

// The refs of the alternatives of choice c other than i: what deciding c for i
// may discard.
void losers(const State& s, std::uint32_t c, std::int32_t i, std::vector<NodeId>& out) {
    const auto& cp = graph_of(s).choices[c];
    for (std::size_t j = 0; j < cp.alternatives.size(); ++j)
        if (static_cast<std::int32_t>(j) != i)
            for_each_ref(FormulaView(&graph_of(s).formulas[cp.alternatives[j]]), [&](TaskId u) { out.push_back(u); });
}

void release(State& s, NodeId x) {
    const Job& job = s.job();
    TaskRun run = s.run(x);
    if (run.actor != no_actor)
        A::actor_task(s)[run.actor] = no_node;
    for (ResourceId r : job.resources(graph_of(s).nodes[x].origin))
        if (s.holder(r) == x)
            A::holders(s) = A::holders(s).set(r, no_node);
}

// After the graph grew: per-node and per-choice vectors follow it.
void install_graph(State& s, detail::Graph g, const std::vector<std::pair<std::uint32_t, Decision>>& preset) {
    auto tasks = A::tasks(s).to_vector();
    tasks.resize(g.nodes.size());
    auto decisions = A::decisions(s).to_vector();
    decisions.resize(g.choices.size());
    for (const auto& [id, d] : preset)
        decisions[id] = d;
    A::tasks(s) = PersistentVector<TaskRun>(tasks);
    A::decisions(s) = PersistentVector<Decision>(decisions);
    A::graph(s) = std::make_shared<const detail::Graph>(std::move(g));
}

void push_node(detail::Graph& g, FormulaNode node, std::uint32_t choice = 0xFFFFFFFFu) {
    g.formulas.push_back(node);
    g.choice_at.push_back(choice);
}

// The conjunction of the exits (a ref when there is one), appended to g.formulas.
void push_exits(detail::Graph& g, const std::vector<NodeId>& exits) {
    if (exits.size() > 1)
        push_node(g, FormulaNode::make(FormulaNode::Kind::all, static_cast<std::uint32_t>(exits.size()) + 1));
    for (NodeId e : exits)
        push_node(g, FormulaNode::make(FormulaNode::Kind::ref, e));
}

// φ & exit1 & ... & exitk, as a new formula (existing choice points keep their ids).
std::uint32_t and_with(detail::Graph& g, std::uint32_t root, const std::vector<NodeId>& exits) {
    FormulaNode top = g.formulas[root];
    auto at = static_cast<std::uint32_t>(g.formulas.size());
    if (top.kind() == FormulaNode::Kind::truth) {
        push_exits(g, exits);
        return at;
    }
    std::uint32_t size = FormulaView(&g.formulas[root]).size();
    bool flatten = top.kind() == FormulaNode::Kind::all;
    auto k = static_cast<std::uint32_t>(exits.size());
    push_node(g, FormulaNode::make(FormulaNode::Kind::all, flatten ? size + k : size + 1 + k));
    for (std::uint32_t i = flatten ? 1 : 0; i < size; ++i)
        push_node(g, g.formulas[root + i], g.choice_at[root + i]);
    for (NodeId e : exits)
        push_node(g, FormulaNode::make(FormulaNode::Kind::ref, e));
    return at;
}

// A copy of the formula at `old` with every ref to t replaced by
// (t | exit1 & ... & exitk), each a new choice point whose id is appended to `made`.
std::uint32_t replace_ref(detail::Graph& g, std::uint32_t old, NodeId t, const std::vector<NodeId>& exits,
                          std::vector<std::uint32_t>& made) {
    FormulaNode node = g.formulas[old];
    auto at = static_cast<std::uint32_t>(g.formulas.size());
    switch (node.kind()) {
    case FormulaNode::Kind::truth:
        g.formulas.push_back(node);
        g.choice_at.push_back(0xFFFFFFFFu);
        return at;
    case FormulaNode::Kind::ref:
        if (node.value() != t) {
            g.formulas.push_back(node);
            g.choice_at.push_back(0xFFFFFFFFu);
            return at;
        }
        push_node(g, FormulaNode::make(FormulaNode::Kind::any,
                                       2 + static_cast<std::uint32_t>(exits.size()) + (exits.size() > 1 ? 1 : 0)),
                  static_cast<std::uint32_t>(g.choices.size()));
        made.push_back(static_cast<std::uint32_t>(g.choices.size()));
        g.choices.emplace_back();
        g.choices.back().corrects = t;
        push_node(g, FormulaNode::make(FormulaNode::Kind::ref, t));
        push_exits(g, exits);
        return at;
    case FormulaNode::Kind::all:
    case FormulaNode::Kind::any: {
        std::vector<std::uint32_t> children;
        for (FormulaView op : FormulaView(&g.formulas[old]))
            children.push_back(g.offset(op));
        g.formulas.push_back(node);
        g.choice_at.push_back(g.choice_at[old]);
        for (std::uint32_t c : children)
            replace_ref(g, c, t, exits, made);
        auto size = static_cast<std::uint32_t>(g.formulas.size() - at);
        g.formulas[at] = FormulaNode::make(node.kind(), size);
        return at;
    }
    }
    return at;
}

// SEMANTICS.md 5: restore and retry, correct around, or fail. A task whose
// actor was lost (`lost`) is restored and retried even with no retries left:
// the task did not fail, its actor left (README: decisions).
void fail(State& s, NodeId x, FailureKind kind, bool lost = false) {
    const Job& job = s.job();
    release(s, x);
    int& failures = A::failures(s);
    ++failures;
    if (lost)
        ++A::loss_failures(s);
    TaskRun run = s.run(x);
    run.actor = no_actor;
    TaskId o = graph_of(s).nodes[x].origin;
    bool within = failures <= s.options().max_failures;
    const bool recoverable = (kind == FailureKind::restorable && (lost || run.failures < job.retries(o))) ||
                             job.correct_block(o) != no_block;
    if (!within && recoverable)
        A::bound_stopped(s);
    if (within && kind == FailureKind::restorable && (lost || run.failures < job.retries(o))) {
        if (!lost)
            ++run.failures;
        run.status = Status::pending;
        BlockId b = job.restore_block(o);
        if (b != no_block) {
            ++run.restores;
            detail::Graph g = graph_of(s);
            auto ids = detail::insert_block(job, g, b, x, run.restores, 0);
            g.nodes[x].formula = and_with(g, g.nodes[x].formula, detail::block_exit_copies(job, b, ids));
            detail::analyse(job, g);
            install_graph(s, std::move(g), {});
        }
        A::tasks(s) = A::tasks(s).set(x, run);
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
            g.nodes[user].formula = replace_ref(g, g.nodes[user].formula, x, exits, made);
        // a goal corrected: the job finishes when the correction's exits are done
        if (auto it = std::find(g.goals.begin(), g.goals.end(), x); it != g.goals.end()) {
            g.goals.erase(it);
            g.goals.insert(g.goals.end(), exits.begin(), exits.end());
        }
        detail::analyse(job, g);
        std::vector<std::pair<std::uint32_t, Decision>> preset;
        for (std::uint32_t c : made)
            preset.emplace_back(c, Decision{1, DecidedBy::correction, x});
        install_graph(s, std::move(g), preset);
    }
    A::tasks(s) = A::tasks(s).set(x, run);
}

bool formula_achievable(FormulaView f, const std::vector<bool>& ach) {
    return evaluate(f, [&](TaskId u) { return bool(ach[u]); });
}

// Choices decided by satisfaction, and re-opened when their alternative can no
// longer be achieved while another can (SEMANTICS.md 3), until nothing changes.
void normalize(State& s) {
    const auto& g = graph_of(s);
    for (std::size_t round = 0; round <= g.choices.size(); ++round) {
        bool changed = false;
        std::vector<bool> ach = compute_achievable(s);
        for (std::uint32_t c = 0; c < g.choices.size(); ++c) {
            const detail::ChoicePoint& cp = g.choices[c];
            if (cp.owner == no_node || s.status(cp.owner) != Status::pending)
                continue;
            Decision d = s.decision(c);
            Decision next = d;
            if (d.alternative < 0) {
                for (std::size_t i = 0; i < cp.alternatives.size(); ++i)
                    if (holds_on_done(s, FormulaView(&g.formulas[cp.alternatives[i]]))) {
                        next = Decision{static_cast<std::int32_t>(i), DecidedBy::satisfied, no_node};
                        break;
                    }
            } else if (!formula_achievable(FormulaView(&g.formulas[cp.alternatives[d.alternative]]), ach)) {
                // re-opened: undecided again, so that the next start (by the level
                // rule) or completion decides it, not the formula's writing order
                for (std::size_t i = 0; i < cp.alternatives.size(); ++i)
                    if (formula_achievable(FormulaView(&g.formulas[cp.alternatives[i]]), ach)) {
                        next = Decision{-1, DecidedBy::reopened, no_node};
                        break;
                    }
            }
            if (!(next == d)) {
                A::decisions(s) = A::decisions(s).set(c, next);
                changed = true;
            }
        }
        if (!changed)
            return;
    }
}

std::optional<NodeId> lookup(const State& s, std::string_view name) {
    if (auto t = s.job().find(name))
        return *t;
    auto it = graph_of(s).by_name.find(std::string(name));
    if (it == graph_of(s).by_name.end())
        return std::nullopt;
    return it->second;
}

Result<NodeId> running_task(const State& s, const std::string& name) {
    auto x = lookup(s, name);
    if (!x)
        return InputError{"unknown task '" + name + "'"};
    Status st = s.status(*x);
    if (st != Status::running)
        return InputError{name + " is not running: it is " + std::string(to_string(st))};
    return *x;
}

Result<ActorId> actor_named(const State& s, const std::string& name) {
    auto a = s.job().find_actor(name);
    if (!a)
        return InputError{"unknown actor '" + name + "'"};
    return *a;
}

} // namespace

Result<State> start(const Job& job, const Scenario& scenario, StartOptions options) {
    if (job.final_task() == no_task)
        return InputError{"the job has no final task"};
    if (scenario.present.size() != job.actor_count() || scenario.level.size() != job.actor_count())
        return InputError{"the scenario does not list the job's " + std::to_string(job.actor_count()) + " actors"};
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        const Actor& actor = job.actor(a);
        if (!scenario.present[a] && !actor.optional)
            return InputError{actor.name + " is not optional: every scenario has it"};
        if (scenario.present[a] && actor.kind == ActorKind::human &&
            (scenario.level[a] < actor.min_level || scenario.level[a] > actor.max_level))
            return InputError{"level " + std::to_string(scenario.level[a]) + " is outside " + actor.name +
                              "'s levels " + std::to_string(actor.min_level) + ".." +
                              std::to_string(actor.max_level)};
    }
    State s;
    A::job(s) = job;
    auto g = std::make_shared<const detail::Graph>(detail::initial_graph(job));
    A::tasks(s) = PersistentVector<TaskRun>(std::vector<TaskRun>(g->nodes.size()));
    A::decisions(s) = PersistentVector<Decision>(std::vector<Decision>(g->choices.size()));
    A::graph(s) = std::move(g);
    A::set_scenario(s, scenario);
    A::actor_task(s).assign(job.actor_count(), no_node);
    A::holders(s) = PersistentVector<NodeId>(std::vector<NodeId>(job.resource_count(), no_node));
    A::options(s) = options;
    normalize(s);
    refresh(s);
    return s;
}

namespace {
// A start decides a choice for its alternative only when that alternative is
// achievable, or none is: deciding for a path the scenario cannot finish would be
// re-opened at once (SEMANTICS.md 3); the choice stays open instead.
bool may_decide(const State& s, std::uint32_t c, std::uint32_t i) {
    const auto& g = graph_of(s);
    const auto& cp = g.choices[c];
    auto achievable = [&](std::uint32_t root) {
        return evaluate(FormulaView(&g.formulas[root]), [&](TaskId u) { return bool(A::ach(s)[u]); });
    };
    if (achievable(cp.alternatives[i]))
        return true;
    for (auto root : cp.alternatives)
        if (achievable(root))
            return false;
    return true;
}

// x starts on actor: it holds the actor and its resources, and decides every
// undecided choice point it is exclusive to (the first start wins).
void start_task(State& s, NodeId x, ActorId actor) {
    const auto& g = graph_of(s);
    TaskRun run = s.run(x);
    run.status = Status::running;
    run.actor = actor;
    run.needed = 0; // x is no longer pending: neither needed nor ready, and it propagates nothing
    A::tasks(s) = A::tasks(s).set(x, run);
    A::actor_task(s)[actor] = x;
    for (ResourceId r : s.job().resources(g.nodes[x].origin))
        A::holders(s) = A::holders(s).set(r, x);
    std::vector<NodeId> ready;
    for (NodeId y : A::ready_of(s))
        if (y != x)
            ready.push_back(y);
    A::ready(s) = std::make_shared<const std::vector<NodeId>>(std::move(ready));
    std::vector<NodeId> candidates;
    for_each_ref(g.formula(x), [&](TaskId u) { candidates.push_back(u); });
    for (auto [c, i] : g.exclusive_in(x))
        if (s.decision(c).alternative < 0 && may_decide(s, c, i)) {
            A::decisions(s) = A::decisions(s).set(c, Decision{static_cast<std::int32_t>(i), DecidedBy::start, x});
            losers(s, c, static_cast<std::int32_t>(i), candidates);
        }
    recheck(s, candidates);
    abandon_unused(s);
}

// x is done: its dependents may become ready, and choices they own may be
// satisfied (SEMANTICS.md 3). Achievability does not change.
void completed(State& s, NodeId x) {
    const auto& g = graph_of(s);
    std::vector<NodeId> ready = A::ready_of(s);
    std::vector<NodeId> candidates;
    for (NodeId d : g.dependents_of(x)) {
        if (s.status(d) != Status::pending)
            continue;
        std::uint32_t root = g.nodes[d].formula;
        for (std::uint32_t k = 0, size = FormulaView(&g.formulas[root]).size(); k < size; ++k) {
            if (g.formulas[root + k].kind() != FormulaNode::Kind::any)
                continue;
            std::uint32_t c = g.choice_at[root + k];
            if (s.decision(c).alternative >= 0)
                continue;
            const auto& cp = g.choices[c];
            for (std::size_t i = 0; i < cp.alternatives.size(); ++i)
                if (holds_on_done(s, FormulaView(&g.formulas[cp.alternatives[i]]))) {
                    A::decisions(s) =
                        A::decisions(s).set(c, Decision{static_cast<std::int32_t>(i), DecidedBy::satisfied, no_node});
                    losers(s, c, static_cast<std::int32_t>(i), candidates);
                    break;
                }
        }
        if (A::need(s, d) && holds_on_done(s, g.formula(d)) &&
            std::find(ready.begin(), ready.end(), d) == ready.end())
            ready.insert(std::upper_bound(ready.begin(), ready.end(), d,
                                          [&](NodeId a, NodeId b) { return g.position[a] < g.position[b]; }),
                         d);
    }
    A::ready(s) = std::make_shared<const std::vector<NodeId>>(std::move(ready));
    recheck(s, candidates);
    abandon_unused(s);
}
} // namespace

namespace {
bool nothing_running(const State& s) {
    for (ActorId a = 0; a < s.job().actor_count(); ++a)
        if (s.busy_with(a) != no_node)
            return false;
    return true;
}

// The next start: the first startable task in scan order; when there is none and
// nothing runs, the level rule is waived for the first ready task an actor can
// take. Level-rule waits can form a cycle (T8 waits for the better-suited T2, T2
// for T24, and T24 needs T8); the rule is a preference and never stops the cell.
std::optional<Assignment> next_start(const State& s) {
    for (NodeId x : A::ready_of(s))
        if (auto actor = pick_actor(s, x))
            return Assignment{x, *actor};
    if (!nothing_running(s))
        return std::nullopt;
    for (NodeId x : A::ready_of(s))
        if (auto actor = pick_actor(s, x, true))
            return Assignment{x, *actor};
    return std::nullopt;
}
} // namespace

Scheduled schedule(const State& in) {
    Scheduled out{in, {}};
    State& s = out.state;
    A::new_transition(s);
    if (finished(s))
        return out;
    // One start at a time, always the first startable task in scan order: a start
    // can make an earlier task startable (it may discard the better-suited
    // equivalent that held it back by the level rule).
    while (auto next = next_start(s)) {
        std::size_t before = s.abandoned().size();
        start_task(s, next->task, next->actor);
        out.assignments.push_back(*next);
        A::stamp_abandoned(s, before, out.assignments.size());
    }
    if (!out.assignments.empty())
        ++A::step(s);
    return out;
}

std::optional<Scheduled> schedule_step(const State& in) {
    if (finished(in))
        return std::nullopt;
    auto next = next_start(in);
    if (!next)
        return std::nullopt;
    Scheduled out{in, {*next}};
    A::new_transition(out.state);
    start_task(out.state, next->task, next->actor);
    A::stamp_abandoned(out.state, 0, 1);
    ++A::step(out.state);
    return out;
}

namespace {

Result<State> observe_impl(const State& in, const Event& event, NodeId resolved) {
    State s = in;
    A::new_transition(s);
    struct Visitor {
        State& s;
        NodeId resolved; ///< the task of a completion or failure, when the caller knows its node
        bool fast = false; ///< a completion: the derived data was kept up to date
        Result<NodeId> target(const std::string& name) const {
            if (resolved == no_node)
                return running_task(s, name);
            if (resolved >= s.node_count())
                return InputError{"no task node " + std::to_string(resolved)};
            if (s.status(resolved) != Status::running)
                return InputError{std::string(node_name(s, resolved)) + " is not running: it is " +
                                  std::string(to_string(s.status(resolved)))};
            return resolved;
        }
        std::optional<InputError> operator()(const Succeeded& e) {
            auto x = target(e.task);
            if (!x.ok())
                return x.error();
            release(s, x.value());
            TaskRun run = s.run(x.value());
            run.status = Status::done;
            run.actor = no_actor;
            A::tasks(s) = A::tasks(s).set(x.value(), run);
            // A task that ran on after its operator's level dropped below it was not
            // achievable; done, it is, and so may be what depends on it: re-derive.
            if (!A::ach(s)[x.value()])
                return std::nullopt;
            completed(s, x.value());
            fast = true;
            return std::nullopt;
        }
        std::optional<InputError> operator()(const Failed& e) {
            auto x = target(e.task);
            if (!x.ok())
                return x.error();
            fail(s, x.value(), e.kind);
            return std::nullopt;
        }
        std::optional<InputError> operator()(const ActorLost& e) {
            auto a = actor_named(s, e.actor);
            if (!a.ok())
                return a.error();
            if (!s.scenario().present[a.value()])
                return InputError{e.actor + " is already absent"};
            A::scenario(s).present[a.value()] = false;
            if (NodeId x = s.busy_with(a.value()); x != no_node)
                fail(s, x, FailureKind::restorable, true);
            return std::nullopt;
        }
        std::optional<InputError> operator()(const ActorJoined& e) {
            auto a = actor_named(s, e.actor);
            if (!a.ok())
                return a.error();
            if (s.scenario().present[a.value()])
                return InputError{e.actor + " is already present"};
            A::scenario(s).present[a.value()] = true;
            return std::nullopt;
        }
        std::optional<InputError> operator()(const LevelChanged& e) {
            auto a = actor_named(s, e.human);
            if (!a.ok())
                return a.error();
            const Actor& actor = s.job().actor(a.value());
            if (actor.kind != ActorKind::human)
                return InputError{e.human + " is a robot: only humans have levels"};
            if (e.level < actor.min_level || e.level > actor.max_level)
                return InputError{"level " + std::to_string(e.level) + " is outside " + e.human + "'s levels " +
                                  std::to_string(actor.min_level) + ".." + std::to_string(actor.max_level)};
            A::scenario(s).level[a.value()] = e.level;
            return std::nullopt;
        }
    };
    Visitor visitor{s, resolved};
    if (auto error = std::visit(visitor, event))
        return *error;
    if (!visitor.fast) { // failures, actors, levels: choices may re-open, achievability changes
        normalize(s);
        refresh(s);
        abandon_unused(s);
    }
    ++A::step(s);
    return s;
}

} // namespace

Result<State> observe(const State& in, const Event& event) { return observe_impl(in, event, no_node); }

Result<State> observe_running(const State& in, NodeId task, std::optional<FailureKind> failure) {
    if (failure)
        return observe_impl(in, Failed{std::string(), *failure}, task);
    return observe_impl(in, Succeeded{std::string()}, task);
}

bool finished(const State& s) {
    for (NodeId goal : graph_of(s).goals)
        if (s.status(goal) != Status::done)
            return false;
    return true;
}

bool final_achievable(const State& s) {
    for (NodeId goal : graph_of(s).goals)
        if (!A::ach(s)[goal])
            return false;
    return true;
}

std::span<const NodeId> goals(const State& s) { return graph_of(s).goals; }

const std::vector<Abandonment>& State::abandoned() const noexcept {
    static const std::vector<Abandonment> none;
    return abandoned_ ? *abandoned_ : none;
}

std::vector<bool> needed_tasks(const State& s) {
    std::vector<bool> out(s.node_count());
    for (NodeId x = 0; x < s.node_count(); ++x)
        out[x] = A::need(s, x);
    return out;
}
std::vector<bool> achievable_tasks(const State& s) { return A::ach(s); }
bool is_achievable(const State& s, NodeId x) { return A::ach(s)[x]; }
const std::vector<NodeId>& ready_tasks(const State& s) { return A::ready_of(s); }

bool is_needed(const State& s, NodeId x) { return A::need(s, x); }

const std::vector<NodeId>& State::discard_candidates() const noexcept {
    static const std::vector<NodeId> none;
    return candidates_ ? *candidates_ : none;
}

bool discarded(const State& s, NodeId x) { return s.status(x) == Status::pending && !A::need(s, x); }

std::optional<ActorId> startable(const State& s, NodeId x) {
    if (auto a = pick_actor(s, x))
        return a;
    auto next = next_start(s); // the level rule waived when the cell would stop
    if (next && next->task == x)
        return next->actor;
    return std::nullopt;
}

std::string_view node_name(const State& s, NodeId x) { return graph_of(s).nodes.at(x).name; }

std::optional<NodeId> find_node(const State& s, std::string_view name) { return lookup(s, name); }

TaskId origin(const State& s, NodeId x) { return graph_of(s).nodes.at(x).origin; }

const std::vector<NodeId>& scan_order(const State& s) { return graph_of(s).order; }

namespace detail {
std::optional<std::pair<NodeId, ActorId>> better_suited_human(const State& s, NodeId x, ActorId a) {
    return better_suited(s, x, a);
}
} // namespace detail

} // namespace hrcplan
