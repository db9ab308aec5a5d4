// Minimal failure sets: a breadth-first search of the core's runs under an
// environment that may fail anything, with the failures used so far in the state.
#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/failure_sets.hpp>

#include <algorithm>
#include <chrono>
#include <deque>
#include <map>
#include <unordered_map>

namespace hrcplan::verify {

std::string describe(const Job& job, const FailureAtom& a) {
    switch (a.kind) {
    case FailureAtom::Kind::restorable:
        return job.qualified_id(a.task) + " restorable";
    case FailureAtom::Kind::non_restorable: // without retries, either kind: the task fails
        return job.qualified_id(a.task) + (job.retries(a.task) > 0 ? " non_restorable" : " fails");
    case FailureAtom::Kind::loss:
        return job.actor(a.actor).name + " lost";
    }
    return "?";
}

namespace {

using Atoms = std::vector<FailureAtom>;

// is a a sub-multiset of b (both sorted)?
bool includes(const Atoms& b, const Atoms& a) { return std::includes(b.begin(), b.end(), a.begin(), a.end()); }

struct SearchNode {
    State state;
    Atoms used;
    std::uint32_t parent;
    std::optional<Event> event;
};

} // namespace

FailureSetsResult minimal_failure_sets(const Job& job, const Scenario& s, const ExploreOptions& options) {
    auto t0 = std::chrono::steady_clock::now();
    FailureSetsResult result;
    result.scenario = s;
    StartOptions so;
    so.max_failures = options.max_failures;
    auto started = start(job, s, so);
    if (!started.ok())
        return result;
    std::vector<SearchNode> nodes;
    std::unordered_map<std::string, std::uint32_t> seen;
    std::deque<std::uint32_t> queue;
    std::map<Atoms, std::uint32_t> blocking; // multiset -> the node that ended blocked with it (first found: shortest)
    auto settle = [](State st) {
        return schedule(st).state; // the moves below are the only choices; schedule() is deterministic
    };
    auto add = [&](State st, Atoms used, std::uint32_t parent, std::optional<Event> ev) {
        std::string key = state_key(st);
        for (const FailureAtom& a : used) {
            key += static_cast<char>(a.kind);
            key.append(reinterpret_cast<const char*>(&a.task), sizeof a.task);
            key.append(reinterpret_cast<const char*>(&a.actor), sizeof a.actor);
        }
        auto [it, fresh] = seen.emplace(std::move(key), static_cast<std::uint32_t>(nodes.size()));
        if (!fresh)
            return;
        nodes.push_back({std::move(st), std::move(used), parent, std::move(ev)});
        queue.push_back(it->second);
    };
    add(settle(started.value()), {}, 0, std::nullopt);
    auto covered = [&](const Atoms& used) {
        for (const auto& [b, node] : blocking)
            if (b.size() <= used.size() && includes(used, b))
                return true;
        return false;
    };
    while (!queue.empty()) {
        if (nodes.size() > options.max_states) {
            result.complete = false;
            break;
        }
        const std::uint32_t i = queue.front();
        queue.pop_front();
        const State cur = nodes[i].state;
        const Atoms used = nodes[i].used;
        if (covered(used))
            continue;
        std::vector<NodeId> running;
        for (ActorId a = 0; a < job.actor_count(); ++a)
            if (cur.busy_with(a) != no_node)
                running.push_back(cur.busy_with(a));
        std::sort(running.begin(), running.end());
        if (running.empty()) {
            if (!finished(cur)) {
                if (used.empty()) {
                    result.nominal_blocks = true;
                    break;
                }
                blocking.emplace(used, i);
            }
            continue;
        }
        const bool budget = static_cast<int>(used.size()) < options.max_failures;
        std::vector<std::pair<Event, std::optional<FailureAtom>>> moves;
        for (NodeId x : running) {
            std::string n(node_name(cur, x));
            moves.push_back({Succeeded{n}, std::nullopt});
            if (!budget)
                continue;
            // without retries a restorable failure does what a non-restorable one does
            // (the same next state): one atom, `T fails`
            if (job.retries(origin(cur, x)) > 0)
                moves.push_back({Failed{n, FailureKind::restorable},
                                 FailureAtom{origin(cur, x), no_actor, FailureAtom::Kind::restorable}});
            moves.push_back({Failed{n, FailureKind::non_restorable},
                             FailureAtom{origin(cur, x), no_actor, FailureAtom::Kind::non_restorable}});
        }
        if (budget && options.actor_loss)
            for (ActorId a = 0; a < job.actor_count(); ++a)
                if (job.actor(a).optional && cur.scenario().present[a])
                    moves.push_back({ActorLost{job.actor(a).name}, FailureAtom{no_task, a, FailureAtom::Kind::loss}});
        for (auto& [ev, atom] : moves) {
            auto next = observe(cur, ev);
            if (!next.ok())
                continue; // cannot happen: every move fits the state
            Atoms u = used;
            if (atom)
                u.insert(std::upper_bound(u.begin(), u.end(), *atom), *atom);
            add(settle(std::move(next).value()), std::move(u), i, ev);
        }
    }
    result.states = nodes.size();
    // the minimal ones: no other blocking multiset inside
    std::vector<const Atoms*> order;
    for (const auto& [b, node] : blocking)
        order.push_back(&b);
    std::stable_sort(order.begin(), order.end(), [](const Atoms* a, const Atoms* b) { return a->size() < b->size(); });
    std::vector<const Atoms*> kept;
    for (const Atoms* b : order) {
        bool minimal = true;
        for (const Atoms* k : kept)
            minimal = minimal && !includes(*b, *k);
        if (!minimal)
            continue;
        kept.push_back(b);
        FailureSet set;
        set.atoms = *b;
        for (std::uint32_t n = blocking.at(*b); nodes[n].event; n = nodes[n].parent)
            set.events.push_back(*nodes[n].event);
        std::reverse(set.events.begin(), set.events.end());
        set.blocked = blocked(nodes[blocking.at(*b)].state).value_or("the job cannot finish");
        result.sets.push_back(std::move(set));
    }
    if (result.nominal_blocks)
        result.sets.clear();
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace hrcplan::verify
