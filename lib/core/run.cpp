// One step of the core and a run as a fold over it (hrcplan/run.hpp).
#include <hrcplan/detail/graph.hpp>
#include <hrcplan/run.hpp>

#include <algorithm>

namespace hrcplan {

std::string_view to_string(EffectKind kind) noexcept {
    switch (kind) {
    case EffectKind::bound_reached:
        return "bound reached";
    case EffectKind::abandoned:
        return "abandoned";
    case EffectKind::recovered:
        return "recovered";
    case EffectKind::discarded:
        return "discarded";
    case EffectKind::started:
        return "started";
    case EffectKind::finished:
        return "finished";
    case EffectKind::blocked:
        return "blocked";
    }
    return "?";
}

std::vector<Assignment> Step::assignments() const {
    std::vector<Assignment> out;
    for (const Effect& e : effects)
        if (e.kind == EffectKind::started)
            out.push_back({e.task, e.actor});
    return out;
}

namespace {

// The move `before` -> observed (when there is an event) -> after (its starts),
// as one ordered list. Discards are looked for among the two transitions'
// candidates only (every node for the opening move): O(what changed), not O(n).
std::vector<Effect> effects_of(const State& before, const Observed* observed,
                               const Scheduled& after, bool first) {
    const State& s = after.state;
    std::vector<Effect> out;
    if (observed && observed->effects.bound_stopped_recovery)
        out.push_back(Effect{EffectKind::bound_reached, no_node, no_actor, no_node, {}});
    auto abandon = [&](const Abandonment& a) {
        out.push_back(Effect{EffectKind::abandoned, a.task, a.actor, no_node, {}});
    };
    if (observed)
        for (const Abandonment& a : observed->effects.abandoned)
            abandon(a);
    const auto& g = detail::graph_of(s);
    for (NodeId x = static_cast<NodeId>(first ? 0 : before.node_count()); x < s.node_count(); ++x)
        if (x >= s.job().top_level_count())
            out.push_back(Effect{EffectKind::recovered, x, no_actor, g.nodes[x].serves, {}});
    std::vector<NodeId> maybe;
    if (first) {
        for (NodeId x = 0; x < s.node_count(); ++x)
            maybe.push_back(x);
    } else {
        if (observed)
            maybe = observed->effects.discard_candidates;
        const auto& more = after.effects.discard_candidates;
        maybe.insert(maybe.end(), more.begin(), more.end());
        std::sort(maybe.begin(), maybe.end());
        maybe.erase(std::unique(maybe.begin(), maybe.end()), maybe.end());
    }
    const auto& starts_abandoned = after.effects.abandoned;
    auto was_abandoned = [&](NodeId x) {
        auto is = [x](const Abandonment& a) { return a.task == x; };
        return std::any_of(starts_abandoned.begin(), starts_abandoned.end(), is) ||
               (observed && std::any_of(observed->effects.abandoned.begin(),
                                        observed->effects.abandoned.end(), is));
    };
    for (NodeId x : maybe) {
        bool was = !first && x < before.node_count() && discarded(before, x);
        if (x < s.node_count() && discarded(s, x) && !was && !was_abandoned(x))
            out.push_back(Effect{EffectKind::discarded, x, no_actor, no_node, {}});
    }
    std::size_t next_abandoned = 0;
    for (std::size_t k = 0; k < after.assignments.size(); ++k) {
        const Assignment& a = after.assignments[k];
        out.push_back(Effect{EffectKind::started, a.task, a.actor, no_node, {}});
        while (next_abandoned < starts_abandoned.size() &&
               starts_abandoned[next_abandoned].after_starts <= k + 1)
            abandon(starts_abandoned[next_abandoned++]);
    }
    while (next_abandoned < starts_abandoned.size())
        abandon(starts_abandoned[next_abandoned++]);
    if (finished(s))
        out.push_back(Effect{EffectKind::finished, no_node, no_actor, no_node, {}});
    else if (auto why = blocked(s))
        out.push_back(Effect{EffectKind::blocked, no_node, no_actor, no_node, std::move(*why)});
    return out;
}

} // namespace

Step opening(const State& initial) {
    Scheduled after = schedule(initial);
    auto effects = effects_of(initial, nullptr, after, true);
    return Step{std::nullopt, std::move(after.state), std::move(effects)};
}

Step schedule_move(const State& state) {
    Scheduled after = schedule(state);
    auto effects = effects_of(state, nullptr, after, false);
    return Step{std::nullopt, std::move(after.state), std::move(effects)};
}

Result<Step> step(const State& state, const Event& event) {
    auto observed = observe_effects(state, event);
    if (!observed.ok())
        return observed.error();
    Scheduled after = schedule(observed.value().state);
    auto effects = effects_of(state, &observed.value(), after, false);
    return Step{event, std::move(after.state), std::move(effects)};
}

Result<Run> replay(const Job& job, const Scenario& scenario, std::span<const Event> events,
                   StartOptions options) {
    auto started = start(job, scenario, options);
    if (!started.ok())
        return started.error();
    Run run{started.value(), {}, std::nullopt};
    run.steps.push_back(opening(run.initial));
    for (std::size_t i = 0; i < events.size(); ++i) {
        auto next = step(run.last(), events[i]);
        if (!next.ok()) {
            run.refused = Refusal{i, events[i], next.error()};
            break;
        }
        run.steps.push_back(std::move(next).value());
    }
    return run;
}

} // namespace hrcplan
