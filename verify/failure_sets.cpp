// Minimal failure sets: a breadth-first search of the core's runs under an
// environment that may fail anything, with the failures used so far in the state.
#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/failure_sets.hpp>

#include "search.hpp"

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
bool includes(const Atoms& b, const Atoms& a) {
    return std::includes(b.begin(), b.end(), a.begin(), a.end());
}

// A state of the frontier: its trace index and the atoms used to reach it.
struct Item {
    std::optional<State> state;
    std::uint32_t index;
    Atoms used;
};

} // namespace

FailureSetsResult minimal_failure_sets(const Job& job, const Scenario& s,
                                       const ExploreOptions& options) {
    struct Release {
        ~Release() { search::release_memory(); } // last, after the states
    } release;
    auto t0 = std::chrono::steady_clock::now();
    FailureSetsResult result;
    result.scenario = s;
    StartOptions so;
    so.max_failures = options.max_failures;
    auto started = start(job, s, so);
    if (!started.ok())
        return result;
    // the visited set holds packed keys (search.hpp) with the atoms used appended;
    // only one BFS level's states are kept, and a trace of (parent, move) per state.
    // Dead tasks leave the key (docs/verification.md, "Dead tasks"): the atoms used,
    // appended, keep which tasks failed.
    search::Packer packer(job, false, false, /*dead_tasks=*/true);
    search::Visited visited(false, 1);
    std::vector<search::Step> trace;
    std::map<Atoms, std::pair<std::uint32_t, std::string>>
        blocking; // multiset -> (trace index, why), first found: shortest
    const std::size_t memory_bound =
        options.max_memory ? options.max_memory : default_memory_bound();
    auto settle = [](State st) {
        return schedule(st)
            .state; // the moves below are the only choices; schedule() is deterministic
    };
    std::vector<std::uint32_t> key;
    std::vector<Item> frontier, next;
    auto add = [&](State st, Atoms used, std::uint32_t parent, std::uint32_t move) {
        packer.pack(st, key);
        for (const FailureAtom& a : used) {
            key.push_back(static_cast<std::uint32_t>(a.kind));
            key.push_back(a.task);
            key.push_back(a.actor);
        }
        if (!visited.insert(key))
            return;
        const auto index = static_cast<std::uint32_t>(trace.size());
        trace.push_back({parent, move});
        next.push_back({std::move(st), index, std::move(used)});
    };
    const State root = settle(started.value());
    add(root, {}, 0, 0);
    auto covered = [&](const Atoms& used) {
        for (const auto& [b, node] : blocking)
            if (b.size() <= used.size() && includes(used, b))
                return true;
        return false;
    };
    using search::MoveKind;
    using search::pack_move;
    std::size_t expanded = 0;
    try {
        while (!next.empty() && !result.nominal_blocks) {
            frontier.swap(next);
            next.clear();
            for (Item& item : frontier) {
                if ((++expanded & 1023) == 0 || &item == &frontier.back()) {
                    if (search::memory_use().resident > memory_bound ||
                        (options.max_states && visited.size() > options.max_states) ||
                        std::chrono::steady_clock::now() >= options.deadline) {
                        result.complete = false;
                        break;
                    }
                }
                const State cur = std::move(*item.state);
                item.state.reset();
                const Atoms& used = item.used;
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
                        blocking.emplace(used, std::pair(item.index, blocked(cur).value_or(
                                                                         "the job cannot finish")));
                    }
                    continue;
                }
                const bool budget = static_cast<int>(used.size()) < options.max_failures;
                std::vector<std::pair<std::uint32_t, std::optional<FailureAtom>>> moves;
                for (NodeId x : running) {
                    moves.push_back({pack_move(MoveKind::succeeded, x), std::nullopt});
                    if (!budget)
                        continue;
                    // without retries a restorable failure does what a non-restorable one does
                    // (the same next state): one atom, `T fails`
                    if (job.retries(origin(cur, x)) > 0)
                        moves.push_back(
                            {pack_move(MoveKind::restorable, x),
                             FailureAtom{origin(cur, x), no_actor, FailureAtom::Kind::restorable}});
                    moves.push_back(
                        {pack_move(MoveKind::non_restorable, x),
                         FailureAtom{origin(cur, x), no_actor, FailureAtom::Kind::non_restorable}});
                }
                if (budget && options.actor_loss)
                    for (ActorId a = 0; a < job.actor_count(); ++a)
                        if (job.actor(a).optional && cur.scenario().present[a])
                            moves.push_back({pack_move(MoveKind::lost, a),
                                             FailureAtom{no_task, a, FailureAtom::Kind::loss}});
                for (auto& [move, atom] : moves) {
                    auto after = search::apply_move(cur, move);
                    if (!after.ok())
                        continue; // cannot happen: every move fits the state
                    Atoms u = used;
                    if (atom)
                        u.insert(std::upper_bound(u.begin(), u.end(), *atom), *atom);
                    add(settle(std::move(after).value()), std::move(u), item.index, move);
                }
            }
            if (!result.complete)
                break;
        }
    } catch (const std::bad_alloc&) {
        result.complete = false;
    }
    frontier.clear();
    next.clear();
    result.states = visited.size();
    // the minimal ones: no other blocking multiset inside
    std::vector<const Atoms*> order;
    for (const auto& [b, node] : blocking)
        order.push_back(&b);
    std::stable_sort(order.begin(), order.end(),
                     [](const Atoms* a, const Atoms* b) { return a->size() < b->size(); });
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
        set.events = search::events_to(root, trace, blocking.at(*b).first);
        set.blocked = blocking.at(*b).second;
        result.sets.push_back(std::move(set));
    }
    if (result.nominal_blocks)
        result.sets.clear();
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace hrcplan::verify
