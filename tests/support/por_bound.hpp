// What any partial-order reduction could save on a job: a measurement, not a
// reduction (docs/verification.md, "Partial-order reduction: what it could save").
//
// A persistent set P in a state s (Godefroid) is a set of enabled moves such that no
// run from s of moves outside P meets a move dependent on one in P. Take the run of
// one move e' outside P: e' must then commute with every e in P at s, that is, e' is
// still enabled after e, e after e', and both orders reach one state. So P is closed
// under "does not commute at s" among the moves enabled at s, and is a union of the
// connected components of that graph. Where the graph is connected, every persistent
// set, whatever independence relation computed it, is every enabled move: no
// persistent-set or stubborn-set reduction (sleep sets included, which only prune
// moves that commute) can skip a move there.
//
// por_bound() searches a scenario breadth first as the explorer does (the same core
// transitions, the same keys: with the dead-task reduction, the reduced graph that a
// partial-order reduction would run on), and in each state applies every pair of
// moves in both orders. It counts the states with two moves or more, those in which
// the graph is connected, and the moves that a persistent set of the smallest
// component would leave out: an upper bound on the transitions any such reduction
// skips in the states it reaches. A reduction computes its sets from a static
// relation, which must hold wherever both moves are enabled: run once recording the
// pairs that ever fail to commute, then again with them, for the bound of the best
// static relation there is.
#pragma once

#include "../../verify/search.hpp"

#include <hrcplan/scenario.hpp>
#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/explore.hpp>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <vector>

namespace hrcplan::testing {

struct PorBound {
    std::size_t states = 0;               ///< states expanded
    std::size_t branching = 0;            ///< of them, with two enabled moves or more
    std::size_t irreducible = 0;          ///< of those, where the graph is connected
    std::size_t moves = 0;                ///< moves enabled, summed over the branching states
    std::size_t skippable = 0;            ///< moves outside the smallest component, summed
    std::size_t pairs = 0, commuting = 0; ///< pairs of enabled moves; of them, commuting
    /// pairs and commuting pairs by the kinds of their moves (search::MoveKind: succeeded,
    /// restorable, non-restorable failure, loss), the smaller kind first
    std::size_t pairs_by_kind[4][4] = {}, commuting_by_kind[4][4] = {};
    /// the branching states where every enabled move is a completion (no failure or loss
    /// left in the budget, or none possible): no failure can follow either, and the
    /// one-step bound is nearest to what a reduction could do there
    std::size_t quiet = 0, quiet_irreducible = 0, quiet_moves = 0, quiet_skippable = 0;
    bool complete = true;  ///< false: max_states stopped the search
    bool violated = false; ///< a property failed on the way (not measured on)

    PorBound& operator+=(const PorBound& o) {
        states += o.states;
        branching += o.branching;
        irreducible += o.irreducible;
        moves += o.moves;
        skippable += o.skippable;
        pairs += o.pairs;
        commuting += o.commuting;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) {
                pairs_by_kind[i][j] += o.pairs_by_kind[i][j];
                commuting_by_kind[i][j] += o.commuting_by_kind[i][j];
            }
        quiet += o.quiet;
        quiet_irreducible += o.quiet_irreducible;
        quiet_moves += o.quiet_moves;
        quiet_skippable += o.quiet_skippable;
        complete = complete && o.complete;
        violated = violated || o.violated;
        return *this;
    }
};

/// A move by what it does, the same in every state: its kind and the task's name (a
/// recovery copy's full name) or the actor's number. A static independence relation
/// relates such names.
using MoveName = std::pair<std::uint32_t, std::string>;
using MovePair = std::pair<MoveName, MoveName>; // the smaller first

/// conflicts: with `record`, the pairs that failed to commute in some state are added;
/// else, when given, a pair commutes only if it is not in the set (the largest static
/// relation that holds in every reachable state: the reduction's best case)
inline PorBound por_bound(const Job& job, const Scenario& scenario,
                          const verify::ExploreOptions& options, std::size_t max_states,
                          std::set<MovePair>* conflicts = nullptr, bool record = false) {
    using Key = std::vector<std::uint32_t>;
    namespace search = verify::search;
    PorBound out;
    StartOptions so;
    so.max_failures = options.max_failures;
    auto started = start(job, scenario, so);
    if (!started.ok()) {
        out.violated = true;
        return out;
    }
    State root = started.value();
    if (search::settle(root)) {
        out.violated = true;
        return out;
    }
    search::Packer packer(job, options.symmetry, false, options.dead_tasks);
    std::set<Key> seen;
    auto key_of = [&](const State& s) {
        Key k;
        packer.pack(s, k);
        return k;
    };
    // the settled successors of s by move, or nothing when a property failed there
    auto successors = [&](const State& s) -> std::optional<std::map<std::uint32_t, State>> {
        std::map<std::uint32_t, State> next;
        std::size_t finished = 0;
        std::atomic<std::size_t> transitions{0};
        auto bad = search::expand_state(
            job, scenario, options, s, 0, 0, finished, transitions,
            [&](State&& t, std::uint32_t m) { next.emplace(m, std::move(t)); });
        if (bad)
            return std::nullopt;
        return next;
    };
    std::vector<State> frontier{root}, following;
    seen.insert(key_of(root));
    while (!frontier.empty()) {
        for (const State& s : frontier) {
            if (seen.size() > max_states) {
                out.complete = false;
                return out;
            }
            ++out.states;
            auto next = successors(s);
            if (!next) {
                out.violated = true;
                return out;
            }
            for (const auto& [m, t] : *next)
                if (seen.insert(key_of(t)).second)
                    following.push_back(t);
            const std::size_t n = next->size();
            if (n < 2)
                continue;
            // after each move: the keys of its successors, by move
            std::vector<std::uint32_t> moves;
            std::vector<std::map<std::uint32_t, Key>> after;
            for (const auto& [m, t] : *next) {
                moves.push_back(m);
                auto then = successors(t);
                if (!then) {
                    out.violated = true;
                    return out;
                }
                std::map<std::uint32_t, Key> keys;
                for (const auto& [m2, u] : *then)
                    keys.emplace(m2, key_of(u));
                after.push_back(std::move(keys));
            }
            auto name_of = [&](std::uint32_t m) -> MoveName {
                const auto kind = m >> 30;
                const std::uint32_t id = m & 0x3FFFFFFFu;
                if (static_cast<search::MoveKind>(kind) == search::MoveKind::lost)
                    return {kind, std::to_string(id)};
                return {kind, std::string(node_name(s, id))};
            };
            // components of "does not commute", by union-find
            std::vector<std::size_t> parent(n);
            std::iota(parent.begin(), parent.end(), std::size_t{0});
            auto find = [&](std::size_t i) {
                while (parent[i] != i)
                    i = parent[i] = parent[parent[i]];
                return i;
            };
            for (std::size_t i = 0; i < n; ++i)
                for (std::size_t j = i + 1; j < n; ++j) {
                    ++out.pairs;
                    auto ij = after[i].find(moves[j]); // j after i
                    auto ji = after[j].find(moves[i]); // i after j
                    bool commute =
                        ij != after[i].end() && ji != after[j].end() && ij->second == ji->second;
                    if (conflicts) {
                        MovePair p{name_of(moves[i]), name_of(moves[j])};
                        if (p.second < p.first)
                            std::swap(p.first, p.second);
                        if (record && !commute)
                            conflicts->insert(p);
                        else if (!record && conflicts->count(p))
                            commute = false; // it does here, but not in every state
                    }
                    const auto ki = moves[i] >> 30, kj = moves[j] >> 30;
                    ++out.pairs_by_kind[std::min(ki, kj)][std::max(ki, kj)];
                    if (commute) {
                        ++out.commuting;
                        ++out.commuting_by_kind[std::min(ki, kj)][std::max(ki, kj)];
                    } else
                        parent[find(i)] = find(j);
                }
            std::map<std::size_t, std::size_t> sizes;
            for (std::size_t i = 0; i < n; ++i)
                ++sizes[find(i)];
            std::size_t smallest = n;
            for (const auto& [root_of, size] : sizes)
                smallest = std::min(smallest, size);
            ++out.branching;
            out.moves += n;
            out.skippable += n - smallest;
            if (sizes.size() == 1)
                ++out.irreducible;
            if (std::all_of(moves.begin(), moves.end(), [](std::uint32_t m) {
                    return static_cast<search::MoveKind>(m >> 30) == search::MoveKind::succeeded;
                })) {
                ++out.quiet;
                out.quiet_moves += n;
                out.quiet_skippable += n - smallest;
                if (sizes.size() == 1)
                    ++out.quiet_irreducible;
            }
        }
        frontier.swap(following);
        following.clear();
    }
    return out;
}

/// por_bound() over every scenario of the job, summed; static_relation: each
/// scenario's best static relation (a first search records its conflicts).
inline PorBound por_bound_job(const Job& job, const verify::ExploreOptions& options,
                              std::size_t max_states, bool static_relation) {
    PorBound total;
    for (const auto& s : scenario_space(job)) {
        std::set<MovePair> conflicts;
        if (static_relation)
            (void)por_bound(job, s, options, max_states, &conflicts, true);
        total += por_bound(job, s, options, max_states, static_relation ? &conflicts : nullptr);
    }
    return total;
}

} // namespace hrcplan::testing
