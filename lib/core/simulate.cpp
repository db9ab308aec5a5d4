// The discrete-event simulator behind `hrcplan simulate`.
#include <hrcplan/detail/graph.hpp>
#include <hrcplan/run.hpp>
#include <hrcplan/simulate.hpp>

#include <algorithm>
#include <limits>

namespace hrcplan {

namespace {

struct Running {
    NodeId node;
    ActorId actor;
    double start, end;
};

struct External {
    double time;
    bool join;
    std::string actor;
};

class Simulator {
  public:
    Simulator(State s, const SimulationScript& script) : state_(std::move(s)), script_(script) {
        for (const auto& [a, t] : script.losses)
            externals_.push_back({t, false, a});
        for (const auto& [a, t] : script.joins)
            externals_.push_back({t, true, a});
        std::stable_sort(externals_.begin(), externals_.end(),
                         [](const External& a, const External& b) { return a.time < b.time; });
        const Job& job = state_.job();
        for (ActorId a = 0; a < job.actor_count(); ++a) {
            summary_.actors.push_back({job.actor(a).name, job.actor(a).kind});
            summary_.actors.back().ever_present = state_.scenario().present[a];
        }
    }

    Simulation run() {
        // every pending task counts as needed before the run, so that what is not
        // needed from the start is reported (and explained) at time 0
        needed_.assign(state_.node_count(), 1);
        full_ = true;
        PersistentVector<Decision> decisions = state_.decisions();
        for (std::size_t events = 0; events < script_.max_events; ++events) {
            Step move = schedule_move(state_);
            state_ = std::move(move.state);
            for (const Effect& e : move.effects) {
                const Job& job = state_.job();
                switch (e.kind) {
                case EffectKind::discarded:
                    take({e.task});
                    break;
                case EffectKind::started: {
                    NodeId x = e.task;
                    if (x < needed_.size())
                        needed_[x] = 0; // running: never needed
                    double d = job.duration(origin(state_, x));
                    running_.push_back({x, e.actor, now_, now_ + d});
                    record("start", std::string(node_name(state_, x)), job.actor(e.actor).name,
                           std::string(job.description(origin(state_, x))));
                    break;
                }
                case EffectKind::abandoned:
                    abandon(Abandonment{e.task, e.actor, 0});
                    break;
                default: // finished and blocked: said below, with the run's times
                    break;
                }
            }
            report_changes(decisions);
            if (finished(state_)) {
                const auto& g = detail::graph_of(state_);
                record("finished", std::string(node_name(state_, g.final)), "",
                       state_.status(g.final) == Status::done
                           ? "the final task is done"
                           : "the correction of the final task is done");
                summary_.finished = true;
                break;
            }
            // blocked as soon as the goals cannot be reached (unless an actor is to join):
            // what still runs cannot help, and the run ends there
            if (!final_achievable(state_) && !join_ahead()) {
                summary_.blocked = blocked(state_).value_or("the final task cannot be reached");
                record("blocked", "", "", summary_.blocked);
                break;
            }
            double next_end = std::numeric_limits<double>::infinity();
            std::size_t next = running_.size();
            for (std::size_t i = 0; i < running_.size(); ++i)
                if (running_[i].end <
                    next_end) { // ties: the first started, which is the first in scan order
                    next_end = running_[i].end;
                    next = i;
                }
            bool external =
                next_external_ < externals_.size() && externals_[next_external_].time <= next_end;
            if (next == running_.size() && !external) {
                auto why = blocked(state_);
                summary_.blocked = why ? *why : "nothing runs and nothing can start";
                record("blocked", "", "", summary_.blocked);
                break;
            }
            double t = external ? std::max(now_, externals_[next_external_].time) : next_end;
            account(t);
            now_ = t;
            if (external) {
                apply_external(externals_[next_external_++]);
            } else {
                complete(next);
            }
            report_changes(decisions); // what the event itself decided or discarded
        }
        summary_.makespan = now_;
        finish_summary();
        return Simulation{std::move(events_), std::move(summary_), std::move(state_)};
    }

  private:
    void record(std::string kind, std::string task, std::string actor, std::string description) {
        events_.push_back(
            {now_, std::move(kind), std::move(task), std::move(actor), std::move(description)});
    }

    // The tasks a transition may have discarded (Effects::discard_candidates).
    void take(const std::vector<NodeId>& candidates) {
        candidates_.insert(candidates_.end(), candidates.begin(), candidates.end());
    }

    // Newly decided or re-decided choices, newly discarded tasks. After a start or
    // a completion Needed only shrinks, and the core's candidates hold every task
    // it dropped: O(what changed). After a failure or an actor's loss or join
    // (choices re-open, recovery copies appear) everything is looked at again.
    void report_changes(PersistentVector<Decision>& decisions) {
        // the choices whose decision changed, the shared parts of the two vectors
        // skipped: O(what changed), not O(choices) an event
        const PersistentVector<Decision>& now_decisions = state_.decisions();
        now_decisions.for_each_difference(decisions, [&](std::size_t c) {
            if (c >= now_decisions.size())
                return;
            const Decision& now = now_decisions[c];
            Decision before = c < decisions.size() ? decisions[c] : Decision{};
            if ((now.alternative >= 0 || now.by == DecidedBy::reopened) && !(now == before) &&
                now.by != DecidedBy::correction)
                record("choice", "", "", describe_choice(state_, c));
        });
        decisions = now_decisions;
        if (full_) {
            std::vector<bool> now_need = needed_tasks(state_);
            for (NodeId x : scan_order(state_))
                if (state_.status(x) == Status::pending && !now_need[x] &&
                    (x >= needed_.size() || needed_[x]))
                    record("discarded", std::string(node_name(state_, x)), "", explain(state_, x));
            needed_.assign(now_need.begin(), now_need.end());
            full_ = false;
            candidates_.clear();
            return;
        }
        const auto& g = detail::graph_of(state_);
        std::sort(candidates_.begin(), candidates_.end(),
                  [&](NodeId a, NodeId b) { return g.position[a] < g.position[b]; });
        candidates_.erase(std::unique(candidates_.begin(), candidates_.end()), candidates_.end());
        for (NodeId x : candidates_) {
            if (x >= needed_.size() || !needed_[x])
                continue;
            if (state_.status(x) != Status::pending) {
                needed_[x] = 0;
                continue;
            }
            if (!is_needed(state_, x)) {
                needed_[x] = 0;
                record("discarded", std::string(node_name(state_, x)), "", explain(state_, x));
            }
        }
        candidates_.clear();
    }

    // Time from now_ to t: busy, idle and functional delay per actor.
    void account(double t) {
        double span = t - now_;
        if (span <= 0)
            return;
        const Job& job = state_.job();
        bool human_busy = false, robot_busy = false;
        for (ActorId a = 0; a < job.actor_count(); ++a) {
            if (!state_.scenario().present[a])
                continue;
            ActorSummary& s = summary_.actors[a];
            s.present += span;
            if (state_.busy_with(a) != no_node) {
                s.busy += span;
                (job.actor(a).kind == ActorKind::human ? human_busy : robot_busy) = true;
            } else {
                s.idle += span;
                if (waits_on_another(a))
                    s.functional_delay += span;
            }
        }
        if (human_busy && robot_busy)
            concurrent_ += span;
    }

    // Some needed pending task that actor a could take waits for a task another
    // actor is running: a dependent of a running task (O(their dependents), not
    // O(n), for each idle actor and event).
    bool waits_on_another(ActorId a) const {
        const auto& g = detail::graph_of(state_);
        const Job& job = state_.job();
        for (ActorId b = 0; b < job.actor_count(); ++b) {
            const NodeId u = state_.busy_with(b);
            if (b == a || u == no_node)
                continue;
            for (NodeId x : g.dependents_of(u))
                if (state_.status(x) == Status::pending && x < needed_.size() && needed_[x] &&
                    can_take(job, g.nodes[x].origin, a, state_.scenario()))
                    return true;
        }
        return false;
    }

    void apply_external(const External& e) {
        std::size_t nodes_before = state_.node_count();
        Event ev = e.join ? Event{ActorJoined{e.actor}} : Event{ActorLost{e.actor}};
        auto a = state_.job().find_actor(e.actor);
        NodeId busy = a ? state_.busy_with(*a) : no_node;
        auto r = observe_effects(state_, ev);
        if (!r.ok()) {
            record("error", "", e.actor, r.error().message);
            return;
        }
        Observed observed = std::move(r).value();
        state_ = std::move(observed.state);
        full_ = true; // presence changed: achievability, choices
        if (e.join && a)
            summary_.actors[*a].ever_present = true;
        record(e.join ? "actor_joined" : "actor_lost", "", e.actor,
               e.actor + (e.join ? " joins" : " is lost"));
        if (busy != no_node) {
            for (std::size_t i = 0; i < running_.size(); ++i)
                if (running_[i].node == busy) {
                    waste(running_[i], now_ - running_[i].start);
                    running_.erase(running_.begin() + static_cast<std::ptrdiff_t>(i));
                    break;
                }
            record("failed", std::string(node_name(state_, busy)), e.actor,
                   std::string("restorable: its actor was lost") +
                       (observed.effects.bound_stopped_recovery
                            ? " (failure bound " + std::to_string(state_.options().max_failures) +
                                  " reached: no recovery)"
                            : ""));
            report_recovery(busy, nodes_before);
        }
        for (const Abandonment& ab : observed.effects.abandoned)
            abandon(ab);
    }

    bool join_ahead() const {
        for (std::size_t i = next_external_; i < externals_.size(); ++i)
            if (externals_[i].join)
                return true;
        return false;
    }

    void waste(const Running& r, double time) {
        summary_.actors[r.actor].wasted += time;
        summary_.wasted += time;
    }

    void complete(std::size_t i) {
        Running r = running_[i];
        running_.erase(running_.begin() + static_cast<std::ptrdiff_t>(i));
        std::string name(node_name(state_, r.node));
        int attempt = ++attempts_[name];
        std::optional<FailureKind> outcome;
        if (auto it = script_.failures.find(name);
            it != script_.failures.end() && static_cast<std::size_t>(attempt) <= it->second.size())
            outcome = it->second[static_cast<std::size_t>(attempt - 1)];
        std::size_t nodes_before = state_.node_count();
        Event ev = outcome ? Event{Failed{name, *outcome}} : Event{Succeeded{name}};
        auto res = observe_effects(state_, ev);
        if (!res.ok()) {
            record("error", name, "", res.error().message);
            return;
        }
        Observed observed = std::move(res).value();
        state_ = std::move(observed.state);
        if (outcome)
            full_ = true; // recovery: choices re-open, copies appear
        else
            take(observed.effects.discard_candidates);
        const std::string& actor = summary_.actors[r.actor].name;
        if (outcome) {
            waste(r, r.end - r.start);
            bool bound = observed.effects.bound_stopped_recovery;
            record("failed", name, actor,
                   std::string(to_string(*outcome)) + " failure" +
                       (bound ? " (failure bound " + std::to_string(state_.options().max_failures) +
                                    " reached: no recovery)"
                              : ""));
            report_recovery(r.node, nodes_before);
        } else {
            ++summary_.actors[r.actor].tasks;
            record("succeeded", name, actor, "");
        }
        for (const Abandonment& ab : observed.effects.abandoned)
            abandon(ab);
    }

    // A running task of no more use: its actor stops; the time so far is wasted.
    void abandon(const Abandonment& ab) {
        for (std::size_t i = 0; i < running_.size(); ++i)
            if (running_[i].node == ab.task) {
                waste(running_[i], now_ - running_[i].start);
                running_.erase(running_.begin() + static_cast<std::ptrdiff_t>(i));
                break;
            }
        record("abandoned", std::string(node_name(state_, ab.task)),
               state_.job().actor(ab.actor).name, explain(state_, ab.task));
    }

    void report_recovery(NodeId failed, std::size_t nodes_before) {
        const auto& g = detail::graph_of(state_);
        std::string name(node_name(state_, failed));
        for (NodeId x = static_cast<NodeId>(nodes_before); x < g.nodes.size(); ++x)
            record("recovery", g.nodes[x].name, "",
                   std::string(g.nodes[x].kind == BlockKind::restore ? "restore" : "correct") +
                       " path for " + name + ": " +
                       std::string(state_.job().description(g.nodes[x].origin)));
        if (g.nodes.size() == nodes_before && state_.status(failed) == Status::pending)
            record("recovery", name, "", "retry of " + name);
    }

    void finish_summary() {
        double human_present = 0, robot_present = 0, human_idle = 0, robot_idle = 0, delay = 0,
               present = 0;
        for (std::size_t a = 0; a < summary_.actors.size(); ++a) {
            const ActorSummary& s = summary_.actors[a];
            double p = s.present;
            (s.kind == ActorKind::human ? human_present : robot_present) += p;
            (s.kind == ActorKind::human ? human_idle : robot_idle) += s.idle;
            delay += s.functional_delay;
            present += p;
        }
        auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
        summary_.fluency.human_idle = ratio(human_idle, human_present);
        summary_.fluency.robot_idle = ratio(robot_idle, robot_present);
        summary_.fluency.concurrent_activity = ratio(concurrent_, summary_.makespan);
        summary_.fluency.functional_delay = ratio(delay, present);
    }

    State state_;
    const SimulationScript& script_;
    std::vector<External> externals_;
    std::size_t next_external_ = 0;
    std::vector<Running> running_;
    std::map<std::string, int> attempts_;
    double concurrent_ = 0;
    double now_ = 0;
    std::vector<TraceEvent> events_;
    SimulationSummary summary_;
    std::vector<char> needed_;       ///< per node: needed at the last report
    std::vector<NodeId> candidates_; ///< may have been discarded since the last report
    bool full_ = true;               ///< since the last report: an event that re-derives all
};

} // namespace

Result<Simulation> simulate(const Job& job, const Scenario& scenario,
                            const SimulationScript& script, StartOptions options) {
    auto s = start(job, scenario, options);
    if (!s.ok())
        return s.error();
    return Simulator(std::move(s).value(), script).run();
}

} // namespace hrcplan
