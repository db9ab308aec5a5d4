// The transitions that start work: start (a new run), schedule and
// schedule_step (who starts what, and what that decides and discards).
#include "transition.hpp"

#include <algorithm>

namespace hrcplan {

using namespace internal;

Result<State> start(const Job& job, const Scenario& scenario, StartOptions options) {
    if (job.final_task() == no_task)
        return InputError{"the job has no final task"};
    if (scenario.present.size() != job.actor_count() || scenario.level.size() != job.actor_count())
        return InputError{"the scenario does not list the job's " +
                          std::to_string(job.actor_count()) + " actors"};
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        const Actor& actor = job.actor(a);
        if (!scenario.present[a] && !actor.optional)
            return InputError{actor.name + " is not optional: every scenario has it"};
        if (scenario.present[a] && actor.kind == ActorKind::human &&
            (scenario.level[a] < actor.min_level || scenario.level[a] > actor.max_level))
            return InputError{"level " + std::to_string(scenario.level[a]) + " is outside " +
                              actor.name + "'s levels " + std::to_string(actor.min_level) + ".." +
                              std::to_string(actor.max_level)};
    }
    Transient t;
    t.job() = job;
    auto g = std::make_shared<const detail::Graph>(detail::initial_graph(job));
    t.tasks() = PersistentVector<TaskRun>(std::vector<TaskRun>(g->nodes.size()));
    t.decisions() = PersistentVector<Decision>(std::vector<Decision>(g->choices.size()));
    t.graph() = std::move(g);
    t.set_scenario(scenario);
    t.actor_task().assign(job.actor_count(), no_node);
    t.holders() = PersistentVector<NodeId>(std::vector<NodeId>(job.resource_count(), no_node));
    t.options() = options;
    normalize(t);
    refresh(t);
    return std::move(t).persistent();
}

namespace {
// A start decides a choice for its alternative only when that alternative is
// achievable, or none is: deciding for a path the scenario cannot finish would be
// re-opened at once (docs/semantics.md#4-when-a-choice-is-decided-and-re-opened); the choice stays
// open instead.
bool may_decide(const State& s, std::uint32_t c, std::uint32_t i) {
    const auto& g = graph_of(s);
    const auto& cp = g.choices[c];
    auto achievable = [&](std::uint32_t root) {
        return achievable_under(FormulaView(&g.formulas[root]), Derived::achievable(s));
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
void start_task(Transient& t, NodeId x, ActorId actor) {
    const State& s = t.view();
    const auto& g = graph_of(s);
    TaskRun run = s.run(x);
    run.status = Status::running;
    run.actor = actor;
    run.needed = 0; // x is no longer pending: neither needed nor ready, and it propagates nothing
    t.tasks() = t.tasks().set(x, run);
    t.actor_task()[actor] = x;
    for (ResourceId r : s.job().resources(g.nodes[x].origin))
        t.holders() = t.holders().set(r, x);
    std::vector<NodeId> ready;
    for (NodeId y : Derived::ready(s))
        if (y != x)
            ready.push_back(y);
    t.ready() = std::make_shared<const std::vector<NodeId>>(std::move(ready));
    std::vector<NodeId> candidates;
    for_each_ref(g.formula(x), [&](TaskId u) { candidates.push_back(u); });
    for (auto [c, i] : g.exclusive_in(x))
        if (s.decision(c).alternative < 0 && may_decide(s, c, i)) {
            t.decisions() =
                t.decisions().set(c, Decision{static_cast<std::int32_t>(i), DecidedBy::start, x});
            losers(s, c, static_cast<std::int32_t>(i), candidates);
        }
    recheck(t, candidates);
    abandon_unused(t);
}
} // namespace

// x is done: its dependents may become ready, and choices they own may be
// satisfied (docs/semantics.md#4-when-a-choice-is-decided-and-re-opened). Achievability does not
// change.
void internal::completed(Transient& t, NodeId x) {
    const State& s = t.view();
    const auto& g = graph_of(s);
    std::vector<NodeId> ready = Derived::ready(s);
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
                    t.decisions() = t.decisions().set(
                        c, Decision{static_cast<std::int32_t>(i), DecidedBy::satisfied, no_node});
                    losers(s, c, static_cast<std::int32_t>(i), candidates);
                    break;
                }
        }
        if (Derived::needed(s, d) && holds_on_done(s, g.formula(d)) &&
            std::find(ready.begin(), ready.end(), d) == ready.end())
            ready.insert(
                std::upper_bound(ready.begin(), ready.end(), d,
                                 [&](NodeId a, NodeId b) { return g.position[a] < g.position[b]; }),
                d);
    }
    t.ready() = std::make_shared<const std::vector<NodeId>>(std::move(ready));
    recheck(t, candidates);
    abandon_unused(t);
}

namespace {
bool nothing_running(const State& s) {
    for (ActorId a = 0; a < s.job().actor_count(); ++a)
        if (s.busy_with(a) != no_node)
            return false;
    return true;
}
} // namespace

// The next start: the first startable task in scan order; when there is none and
// nothing runs, the level rule is waived for the first ready task an actor can
// take. Level-rule waits can form a cycle (T8 waits for the better-suited T2, T2
// for T24, and T24 needs T8); the rule is a preference and never stops the cell.
std::optional<Assignment> internal::next_start(const State& s) {
    for (NodeId x : Derived::ready(s))
        if (auto actor = pick_actor(s, x))
            return Assignment{x, *actor};
    if (!nothing_running(s))
        return std::nullopt;
    for (NodeId x : Derived::ready(s))
        if (auto actor = pick_actor(s, x, true))
            return Assignment{x, *actor};
    return std::nullopt;
}

Scheduled schedule(const State& in) {
    Transient t(in);
    const State& s = t.view();
    std::vector<Assignment> assignments;
    if (finished(s))
        return Scheduled{std::move(t).persistent(), {}, {}};
    // One start at a time, always the first startable task in scan order: a start
    // can make an earlier task startable (it may discard the better-suited
    // equivalent that held it back by the level rule).
    while (auto next = next_start(s)) {
        std::size_t before = t.effects().abandoned.size();
        start_task(t, next->task, next->actor);
        assignments.push_back(*next);
        t.stamp_abandoned(before, assignments.size());
    }
    if (!assignments.empty())
        ++t.step();
    Effects effects = t.take_effects();
    return Scheduled{std::move(t).persistent(), std::move(assignments), std::move(effects)};
}

std::optional<Scheduled> schedule_step(const State& in) {
    if (finished(in))
        return std::nullopt;
    auto next = next_start(in);
    if (!next)
        return std::nullopt;
    Transient t(in);
    start_task(t, next->task, next->actor);
    t.stamp_abandoned(0, 1);
    ++t.step();
    Effects effects = t.take_effects();
    return Scheduled{std::move(t).persistent(), {*next}, std::move(effects)};
}

} // namespace hrcplan
