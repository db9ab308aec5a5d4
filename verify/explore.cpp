// The explicit-state explorer over the pure core: breadth first over the states
// schedule() leaves, one environment move per transition, every property checked
// on the way. Nothing here re-implements the scheduler; it drives the core.
#include <hrcplan/codec.hpp>
#include <hrcplan/detail/graph.hpp>
#include <hrcplan/run.hpp>
#include <hrcplan/scheduler.hpp>
#include <hrcplan/simulate.hpp>
#include <hrcplan/verify/explore.hpp>

#include "search.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include <sys/resource.h>
#include <unistd.h>

namespace hrcplan::verify {

const char* to_string(Property p) noexcept {
    switch (p) {
    case Property::needed:
        return "I1";
    case Property::recovery:
        return "I2";
    case Property::progress:
        return "I3";
    case Property::safety:
        return "I4";
    case Property::level_rule:
        return "I5";
    case Property::termination:
        return "I6";
    case Property::resilience:
        return "I7";
    }
    return "?";
}

const char* describe(Property p) noexcept {
    switch (p) {
    case Property::needed:
        return "no two equivalent paths active (a task starts only while needed)";
    case Property::recovery:
        return "recovery keeps the final task reachable";
    case Property::progress:
        return "progress: no deadlock";
    case Property::safety:
        return "safety: actors, resources, precedence, availability and levels";
    case Property::level_rule:
        return "the level rule";
    case Property::termination:
        return "termination";
    case Property::resilience:
        return "resilience: every run within the failure bound finishes";
    }
    return "?";
}

// Canonical, so that two histories reaching the same situation give one key: the
// core numbers recovery copies and choice points in the order failures happened,
// and keeps the choice points of formulas a recovery replaced. Nodes in scan order
// (copies by name before the task they serve), each with its data and the
// decisions of the choice points in its current formula, in prefix order.
std::string state_key(const State& s) {
    const detail::Graph& g = detail::graph_of(s);
    std::string k;
    const std::size_t n = s.node_count();
    k.reserve(n * 8 + 64);
    auto put = [&](std::uint32_t v) { k.append(reinterpret_cast<const char*>(&v), sizeof v); };
    std::vector<NodeId> order(g.order.begin(), g.order.end());
    std::stable_sort(order.begin(), order.end(), [&](NodeId a, NodeId b) {
        NodeId sa = g.nodes[a].serves == no_node ? a : g.nodes[a].serves;
        NodeId sb = g.nodes[b].serves == no_node ? b : g.nodes[b].serves;
        if (sa != sb)
            return g.position[sa] < g.position[sb];
        bool ca = g.nodes[a].serves != no_node, cb = g.nodes[b].serves != no_node;
        if (ca != cb)
            return ca; // copies first
        return g.nodes[a].name < g.nodes[b].name;
    });
    put(static_cast<std::uint32_t>(n));
    for (NodeId x : order) {
        if (g.nodes[x].serves != no_node) {
            k += g.nodes[x].name;
            k += '\0';
        }
        const TaskRun& r = s.run(x);
        k += static_cast<char>(r.status);
        k += static_cast<char>(r.failures);
        k += static_cast<char>(r.restores);
        k += static_cast<char>(r.corrections);
        if (r.status == Status::running)
            put(r.actor);
        const std::uint32_t root = g.nodes[x].formula;
        const std::uint32_t size = FormulaView(&g.formulas[root]).size();
        for (std::uint32_t i = 0; i < size; ++i)
            if (g.formulas[root + i].kind() == FormulaNode::Kind::any)
                k += static_cast<char>(s.decision(g.choice_at[root + i]).alternative + 1);
    }
    const Scenario& sc = s.scenario();
    for (std::size_t a = 0; a < sc.present.size(); ++a) {
        k += static_cast<char>(sc.present[a]);
        k += static_cast<char>(sc.level[a]);
    }
    put(static_cast<std::uint32_t>(s.failures()));
    put(static_cast<std::uint32_t>(s.loss_failures()));
    return k;
}

namespace {

using Clock = std::chrono::steady_clock;

std::string name(const State& s, NodeId x) {
    return std::string(node_name(s, x));
}

// failures and losses used so far: the core counts failures; a loss is an
// optional actor present at the start and absent now; the loss of a busy actor
// fails its task too, but it is one event (docs/semantics.md#12-the-environment-of-verification)
int budget_used(const State& s, const Scenario& initial) {
    int lost = 0;
    for (std::size_t a = 0; a < initial.present.size(); ++a)
        lost += initial.present[a] && !s.scenario().present[a];
    return s.failures() - s.loss_failures() + lost;
}

std::size_t done_count(const State& x) {
    std::size_t d = 0;
    for (NodeId y = 0; y < x.node_count(); ++y)
        d += x.status(y) == Status::done;
    return d;
}

} // namespace

bool handles_non_restorable(const State& s, NodeId x) {
    if (s.job().correct_block(origin(s, x)) != no_block)
        return true;
    // the job can still finish without x: every goal achievable with x failed
    const detail::Graph& g = detail::graph_of(s);
    std::vector<bool> ach(s.node_count(), false);
    for (NodeId y : g.topo) {
        Status st = s.status(y);
        ach[y] = y != x &&
                 (st == Status::done ||
                  (st != Status::failed && admissible(s.job(), g.nodes[y].origin, s.scenario()) &&
                   evaluate(g.formula(y), [&](NodeId u) { return bool(ach[u]); })));
    }
    for (NodeId goal : goals(s))
        if (!ach[goal])
            return false;
    return true;
}

namespace {

// I1, I4, I5 for one start, on its exact pre-state
std::optional<std::pair<Property, std::string>> check_start(const State& pre, const Assignment& a) {
    const Job& job = pre.job();
    const NodeId t = a.task;
    const TaskId o = origin(pre, t);
    const Scenario& sc = pre.scenario();
    auto bad = [&](Property p, std::string why) {
        return std::make_optional(
            std::pair{p, name(pre, t) + " started on " + job.actor(a.actor).name + ": " + why});
    };
    if (pre.status(t) != Status::pending)
        return bad(Property::safety, "it was " + std::string(to_string(pre.status(t))));
    if (!evaluate(detail::graph_of(pre).formula(t),
                  [&](NodeId u) { return pre.status(u) == Status::done; }))
        return bad(Property::safety, "its precedence did not hold");
    if (!sc.present[a.actor])
        return bad(Property::safety, "the actor is absent");
    if (pre.busy_with(a.actor) != no_node)
        return bad(Property::safety, "the actor was running " + name(pre, pre.busy_with(a.actor)));
    for (ResourceId r : job.resources(o))
        if (pre.holder(r) != no_node)
            return bad(Property::safety, std::string(job.resource_name(r)) + " was held by " +
                                             name(pre, pre.holder(r)));
    if (!can_take(job, o, a.actor, sc))
        return bad(Property::safety, "the actor cannot take it (kind or level)");
    auto needed = [&](NodeId u) { return is_needed(pre, u); };
    auto ach = [&](NodeId u) { return is_achievable(pre, u); };
    if (!needed(t))
        return bad(Property::needed, "it was not needed (discarded)");
    if (job.is_human_task(o)) {
        // the level rule, unless the scheduler's waiver applies (nothing running)
        bool something_runs = false;
        for (ActorId b = 0; b < job.actor_count(); ++b)
            something_runs = something_runs || pre.busy_with(b) != no_node;
        if (something_runs) {
            const int L = sc.level[a.actor];
            for (NodeId e : detail::graph_of(pre).equivalents(t)) {
                int le = job.level(origin(pre, e));
                // only an equivalent the operator can take suits them better
                if (job.is_human_task(origin(pre, e)) &&
                    can_take(job, origin(pre, e), a.actor, sc) && needed(e) && ach(e) &&
                    job.level(o) < le && le <= L)
                    return bad(Property::level_rule, "the equivalent " + name(pre, e) +
                                                         " needs level " + std::to_string(le) +
                                                         ", which " + job.actor(a.actor).name +
                                                         " has (level " + std::to_string(L) + ")");
            }
            // across the team: no ready, higher-level equivalent that another free
            // human could take now under the paper's rule
            // (docs/semantics.md#7-startable-and-the-level-rule)
            for (NodeId e : detail::graph_of(pre).equivalents(t)) {
                const TaskId eo = origin(pre, e);
                const int le = job.level(eo);
                if (!job.is_human_task(eo) || !needed(e) || !ach(e) || le <= job.level(o) ||
                    !evaluate(detail::graph_of(pre).formula(e),
                              [&](NodeId u) { return pre.status(u) == Status::done; }))
                    continue;
                bool free_resources = true;
                for (ResourceId r : job.resources(eo))
                    free_resources = free_resources && pre.holder(r) == no_node;
                if (!free_resources)
                    continue;
                for (ActorId b = 0; b < job.actor_count(); ++b) {
                    if (b == a.actor || job.actor(b).kind != ActorKind::human ||
                        pre.busy_with(b) != no_node || !can_take(job, eo, b, sc))
                        continue;
                    bool paper_rule = true;
                    for (NodeId f : detail::graph_of(pre).equivalents(e)) {
                        const int lf = job.level(origin(pre, f));
                        paper_rule =
                            paper_rule && !(job.is_human_task(origin(pre, f)) &&
                                            can_take(job, origin(pre, f), b, sc) && needed(f) &&
                                            ach(f) && le < lf && lf <= sc.level[b]);
                    }
                    if (paper_rule)
                        return bad(Property::level_rule,
                                   "the equivalent " + name(pre, e) + " (level " +
                                       std::to_string(le) + ") could start on " +
                                       job.actor(b).name + ", who suits it better");
                }
            }
        }
    }
    return std::nullopt;
}

// A state of the frontier, packed (docs/verification.md#the-packed-frontier): where
// its bytes begin in the level's buffer, and its index in the trace.
struct Item {
    std::size_t at;
    std::uint32_t index;
};

// A new state found while expanding one level, before it gets its index: packed
// in its worker's buffer.
struct Pending {
    std::size_t at;
    std::uint32_t parent;
    std::uint32_t move;
};

struct Local {
    std::vector<std::uint32_t> key;
    std::vector<std::uint8_t> bytes; ///< the new states, packed
    std::vector<Pending> out;
    std::size_t finished = 0;
};

} // namespace

namespace search {

// schedule() step by step, checking every start; what broke, if a start did
std::optional<std::pair<Property, std::string>> settle(State& st, const CoreSteps& core) {
    auto next = [&] { return core.step ? core.step(st) : schedule_step(st); };
    while (auto step = next()) {
        for (const Assignment& a : step->assignments)
            if (auto bad = check_start(st, a))
                return bad;
        st = std::move(step->state);
    }
    return std::nullopt;
}

// one state's moves and successors
std::optional<Found> expand_state(const Job& job, const Scenario& s, const ExploreOptions& options,
                                  const State& cur, std::uint32_t index, std::size_t position,
                                  std::size_t& finished_count,
                                  std::atomic<std::size_t>& transitions, const Emit& emit) {
    std::vector<NodeId> running;
    for (NodeId x = 0; x < cur.node_count(); ++x)
        if (cur.status(x) == Status::running)
            running.push_back(x);
    if (running.empty()) {
        if (finished(cur)) {
            ++finished_count;
            return std::nullopt;
        }
        if (final_achievable(cur))
            return Found{Property::progress,
                         "nothing runs and nothing can start, though the final task " +
                             std::string(job.id(job.final_task())) +
                             " is still achievable: " + blocked(cur).value_or("deadlock"),
                         index,
                         std::nullopt,
                         position,
                         0};
        return Found{Property::resilience,
                     "the run ends blocked: " + blocked(cur).value_or("?"),
                     index,
                     std::nullopt,
                     position,
                     0};
    }
    using search::MoveKind;
    using search::pack_move;
    const bool budget = budget_used(cur, s) < options.max_failures;
    std::vector<std::uint32_t> moves;
    for (NodeId x : running) {
        moves.push_back(pack_move(MoveKind::succeeded, x));
        if (!budget)
            continue;
        if (cur.run(x).failures < job.retries(origin(cur, x)))
            moves.push_back(pack_move(MoveKind::restorable, x));
        if (handles_non_restorable(cur, x))
            moves.push_back(pack_move(MoveKind::non_restorable, x));
    }
    if (budget && options.actor_loss)
        for (ActorId a = 0; a < job.actor_count(); ++a)
            if (job.actor(a).optional && cur.scenario().present[a])
                moves.push_back(pack_move(MoveKind::lost, a));
    const bool achievable_before = final_achievable(cur);
    const auto progress =
        std::pair(budget_used(cur, s), done_count(cur)); // I6's ranking before the move
    transitions.fetch_add(moves.size(), std::memory_order_relaxed);
    for (std::size_t k = 0; k < moves.size(); ++k) {
        const std::uint32_t m = moves[k];
        auto found = [&](Property p, std::string message) {
            return Found{p, std::move(message), index, m, position, k + 1};
        };
        auto next = search::take_move(cur, m, options.core);
        auto ev = [&] { return search::unpack_move(cur, m); }; // names, for messages only
        if (!next.ok())
            return found(Property::safety,
                         "the core rejected a fitting event: " + next.error().message);
        // I2: a failure the job's recovery paths cover keeps the final task achievable
        const auto kind = static_cast<MoveKind>(m >> 30);
        if ((kind == MoveKind::restorable || kind == MoveKind::non_restorable) &&
            achievable_before && !final_achievable(next.value())) {
            const TaskId o = origin(cur, m & 0x3FFFFFFFu);
            BlockId b = kind == MoveKind::restorable ? job.restore_block(o) : job.correct_block(o);
            bool covered = b != no_block;
            if (covered)
                for (TaskId y = job.block(b).first; y < job.block(b).first + job.block(b).count;
                     ++y)
                    covered = covered && admissible(job, y, next.value().scenario());
            if (covered)
                return found(Property::recovery,
                             "after " + describe(ev()) +
                                 " the final task is no longer achievable, though the " +
                                 std::string(to_string(job.block(b).kind)) + " path of " +
                                 std::string(job.id(o)) +
                                 " is admissible: " + blocked(next.value()).value_or("?"));
        }
        State st = std::move(next).value();
        if (auto bad = settle(st, options.core))
            return found(bad->first, std::move(bad->second));
        // I6: (budget used, tasks done) grows with every move, and both are bounded
        if (std::pair(budget_used(st, s), done_count(st)) <= progress)
            return found(Property::termination,
                         "after " + describe(ev()) + " the run made no progress: it may not end");
        emit(std::move(st), m);
    }
    return std::nullopt;
}

} // namespace search

namespace {

using search::Found;

std::size_t virtual_memory_bound() {
    rlimit rl{};
    if (getrlimit(RLIMIT_AS, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY)
        return 0;
    return static_cast<std::size_t>(rl.rlim_cur) / 10 * 9;
}

std::string megabytes(std::size_t bytes) {
    return std::to_string((bytes + 500'000) / 1'000'000) + " MB";
}

} // namespace

std::size_t default_memory_bound() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    std::size_t bound = pages > 0 && page > 0
                            ? static_cast<std::size_t>(pages) * static_cast<std::size_t>(page) / 2
                            : std::size_t{4} << 30;
    rlimit rl{};
    if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
        bound = std::min(bound, static_cast<std::size_t>(rl.rlim_cur) / 10 * 8);
    return bound;
}

namespace {

// keep_trace: a (parent, move) per state, for the counterexample; compact mode
// searches without it (8 bytes a state) and, when it finds a violation, again with it
ExploreResult search_states(const Job& job, const Scenario& s, const ExploreOptions& options,
                            bool keep_trace) {
    struct Release {
        ~Release() {
            search::release_memory();
        } // last, after the visited set, the trace and the states
    } release;
    auto t0 = Clock::now();
    ExploreResult result;
    result.scenario = s;
    result.compact = options.compact;
    result.threads = std::max(1u, options.threads);
    StartOptions so;
    so.max_failures = options.max_failures;
    auto started = start(job, s, so);
    if (!started.ok()) {
        result.violation = Counterexample{Property::safety, started.error().message, s, {}};
        return result;
    }
    search::Packer packer(job, options.symmetry, false, options.dead_tasks);
    result.symmetry_classes = packer.classes().size();
    result.dead_tasks = options.dead_tasks;
    search::Visited visited(options.compact, std::max(1u, options.threads));
    std::vector<search::Step> trace;
    const std::size_t memory_bound =
        options.max_memory ? options.max_memory : default_memory_bound();
    const std::size_t virtual_bound = virtual_memory_bound();
    const std::size_t resident_at_start = search::memory_use().resident;
    std::size_t peak_resident = resident_at_start;

    State root = started.value();
    if (auto bad = search::settle(root, options.core)) {
        result.violation = Counterexample{bad->first, bad->second, s, {}};
        return result;
    }
    // the frontier packed: one level's bytes, unpacked by the codec that packed
    // them; the next level's are packed by the other (its tables then cleared)
    StateCodec codecs[2];
    int current = 0;
    std::vector<std::uint8_t> level_bytes;
    std::vector<Item> frontier;
    {
        std::vector<std::uint32_t> key;
        packer.pack(root, key);
        visited.insert(key);
        if (options.visit)
            options.visit(root);
        trace.push_back({0, 0});
        codecs[current].pack(root, level_bytes);
        frontier.push_back({0, 0});
    }
    std::atomic<std::size_t> transitions{0};

    // one state's moves and successors, each new one kept for the next level
    auto expand = [&](const Item& item, std::size_t position,
                      Local& local) -> std::optional<Found> {
        const State cur = codecs[current].unpack(level_bytes.data() + item.at);
        StateCodec& next = codecs[1 - current];
        return search::expand_state(job, s, options, cur, item.index, position, local.finished,
                                    transitions, [&](State&& st, std::uint32_t m) {
                                        packer.pack(st, local.key);
                                        if (visited.insert(local.key)) {
                                            if (options.visit)
                                                options.visit(st);
                                            const std::size_t at = local.bytes.size();
                                            next.pack(st, local.bytes);
                                            local.out.push_back({at, item.index, m});
                                        }
                                    });
    };

    std::mutex report_mutex; // the finding, the stop reason, progress
    auto last_report = Clock::now();
    std::atomic<std::int64_t> last_watch{0};
    std::string stopped;
    std::size_t depth = 0;
    constexpr std::size_t chunk = 64;
    const unsigned threads = result.threads;
    while (!frontier.empty()) {
        std::atomic<std::size_t> next_chunk{0};
        std::atomic<std::size_t> stop_at{frontier.size()};
        std::atomic<bool> halt{false};
        std::optional<Found> found;
        std::vector<Local> locals(threads);
        // bounds and progress, by whichever worker gets there about once in a while
        auto watch = [&](bool now_anyway) {
            const auto ns =
                std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
            if (!now_anyway && ns - last_watch.load(std::memory_order_relaxed) < 50'000'000)
                return;
            last_watch = ns;
            std::unique_lock lock(report_mutex, std::try_to_lock);
            if (!lock.owns_lock())
                return;
            const auto mem = search::memory_use();
            peak_resident = std::max(peak_resident, mem.resident);
            const std::size_t states = visited.size();
            if (stopped.empty()) {
                if (mem.resident > memory_bound)
                    stopped =
                        "the memory bound (" + megabytes(memory_bound) + " resident; --max-memory)";
                else if (virtual_bound && mem.virtual_size > virtual_bound)
                    stopped = "the address-space limit (ulimit -v)";
                else if (options.max_states && states > options.max_states)
                    stopped = "the state bound (" + std::to_string(options.max_states) + " states)";
                else if (Clock::now() >= options.deadline)
                    stopped = "the time bound (--max-time)";
                if (!stopped.empty())
                    halt = true;
            }
            const auto now = Clock::now();
            if (options.progress &&
                now - last_report >= std::chrono::duration<double>(options.progress_interval)) {
                last_report = now;
                options.progress(
                    ExploreProgress{states, transitions.load(std::memory_order_relaxed), depth,
                                    std::chrono::duration<double>(now - t0).count(), mem.resident});
            }
        };
        auto worker = [&](unsigned w) {
            Local& local = locals[w];
            try {
                while (!halt) {
                    const std::size_t b = next_chunk.fetch_add(chunk);
                    if (b >= stop_at.load())
                        break;
                    const std::size_t e = std::min(b + chunk, frontier.size());
                    for (std::size_t p = b; p < e && p < stop_at.load(); ++p)
                        if (auto f = expand(frontier[p], p, local)) {
                            std::lock_guard lock(report_mutex);
                            if (!found || f->before(*found))
                                found = std::move(f);
                            stop_at = std::min(stop_at.load(), p);
                            break;
                        }
                    watch(false);
                }
            } catch (const std::bad_alloc&) {
                std::lock_guard lock(report_mutex);
                if (stopped.empty())
                    stopped = "memory: an allocation failed";
                halt = true;
            }
        };
        if (threads == 1) {
            worker(0);
        } else {
            std::vector<std::thread> pool;
            for (unsigned w = 0; w < threads; ++w)
                pool.emplace_back(worker, w);
            for (auto& t : pool)
                t.join();
        }
        for (const Local& local : locals)
            result.finished += local.finished;
        if (!found)
            watch(true); // the bounds, at least once a level
        if (found) {
            result.violation =
                Counterexample{found->property, found->message, s,
                               keep_trace ? search::events_to(root, trace, found->parent,
                                                              found->move, options.core)
                                          : std::vector<Event>{}};
            break;
        }
        if (!stopped.empty()) {
            result.complete = false;
            result.stopped = stopped;
            break;
        }
        frontier.clear();
        level_bytes.clear();
        codecs[current].clear(); // the level's graphs and scenarios, no longer named
        current = 1 - current;
        try {
            for (Local& local : locals) {
                const std::size_t base = level_bytes.size();
                level_bytes.insert(level_bytes.end(), local.bytes.begin(), local.bytes.end());
                for (Pending& p : local.out) {
                    std::uint32_t index = 0;
                    if (keep_trace) {
                        index = static_cast<std::uint32_t>(trace.size());
                        trace.push_back({p.parent, p.move});
                    }
                    frontier.push_back({base + p.at, index});
                }
                local.bytes = {};
                local.out = {};
            }
        } catch (const std::bad_alloc&) {
            result.complete = false;
            result.stopped = "memory: an allocation failed";
            break;
        }
        if (!frontier.empty())
            result.max_depth = ++depth;
    }
    result.states = visited.size();
    result.transitions = transitions.load();
    result.stored_bytes = visited.bytes() + trace.capacity() * sizeof(search::Step);
    result.omission_probability = visited.omission_probability();
    peak_resident = std::max(peak_resident, search::memory_use().resident);
    result.memory_bytes = peak_resident > resident_at_start ? peak_resident - resident_at_start : 0;
    result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return result;
}

} // namespace

ExploreResult explore(const Job& job, const Scenario& s, const ExploreOptions& options) {
    if (!options.compact)
        return search_states(job, s, options, true);
    ExploreResult first = search_states(job, s, options, false);
    if (!first.violation)
        return first;
    // the same search with the trace meets the violation at the same depth: the
    // fingerprints, and so what looks visited, are the same
    ExploreResult traced = search_states(job, s, options, true);
    if (!traced.violation) { // another order of two workers' finds: keep the verdict
        first.violation->message += " (its events could not be recovered)";
        return first;
    }
    traced.seconds += first.seconds;
    traced.memory_bytes = std::max(traced.memory_bytes, first.memory_bytes);
    return traced;
}

std::vector<SinglePoint> single_points_of_failure(const Job& job,
                                                  const std::vector<Scenario>& scenarios) {
    bool complete = true;
    return single_points_of_failure(job, scenarios, std::chrono::steady_clock::time_point::max(),
                                    complete);
}

std::vector<SinglePoint> single_points_of_failure(const Job& job,
                                                  const std::vector<Scenario>& scenarios,
                                                  std::chrono::steady_clock::time_point deadline,
                                                  bool& complete) {
    complete = true;
    std::vector<SinglePoint> out;
    auto space = scenarios.empty() ? scenario_space(job, 4096) : scenarios;
    // each scenario's nominal run once; a task it never starts cannot fail in it
    // (the run with its failure scripted is the nominal run, which finishes)
    std::vector<std::vector<bool>> started(space.size());
    for (std::size_t i = 0; i < space.size(); ++i) {
        if (std::chrono::steady_clock::now() >= deadline) {
            complete = false;
            return out;
        }
        auto nominal = simulate(job, space[i], {});
        if (!nominal.ok() || !nominal.value().summary.finished)
            continue; // infeasible scenarios are check's business
        started[i].assign(job.top_level_count(), false);
        for (const auto& e : nominal.value().events)
            if (e.kind == "start")
                if (auto t = job.find(e.task); t && *t < job.top_level_count())
                    started[i][*t] = true;
    }
    for (TaskId t = 0; t < job.top_level_count(); ++t)
        for (std::size_t i = 0; i < space.size(); ++i) {
            if (started[i].empty() || !started[i][t])
                continue;
            if (std::chrono::steady_clock::now() >= deadline) {
                complete = false;
                return out;
            }
            SimulationScript script;
            script.failures[std::string(job.id(t))] = {FailureKind::non_restorable};
            auto sim = simulate(job, space[i], script);
            if (sim.ok() && !sim.value().summary.finished) {
                out.push_back({t, space[i], sim.value().summary.blocked});
                break;
            }
        }
    return out;
}

Replayed replay_events(const Job& job, const Scenario& s, const std::vector<Event>& events,
                       int max_failures) {
    Replayed r;
    StartOptions so;
    so.max_failures = max_failures;
    auto run = hrcplan::replay(job, s, events, so);
    if (!run.ok()) {
        r.fits = false;
        r.lines.push_back(run.error().message);
        return r;
    }
    auto started_text = [&](const Step& move) {
        std::string out;
        for (const auto& a : move.assignments())
            out += (out.empty() ? "" : ", ") + std::string(node_name(move.state, a.task)) + " on " +
                   job.actor(a.actor).name;
        return out.empty() ? std::string("-") : out;
    };
    const auto& steps = run.value().steps;
    r.lines.push_back("   0  (start)" + std::string(28, ' ') + started_text(steps.front()));
    for (std::size_t i = 1; i < steps.size(); ++i) {
        std::string ev = describe(*steps[i].event);
        std::string num = std::to_string(i);
        r.lines.push_back(std::string(4 - std::min<std::size_t>(4, num.size()), ' ') + num + "  " +
                          ev + std::string(ev.size() < 35 ? 35 - ev.size() : 1, ' ') +
                          started_text(steps[i]));
    }
    if (const auto& refused = run.value().refused) {
        r.fits = false;
        r.lines.push_back("event " + describe(refused->event) +
                          " does not fit: " + refused->error.message);
        return r;
    }
    const State& cur = run.value().last();
    r.finished = finished(cur);
    r.blocked = blocked(cur);
    return r;
}

} // namespace hrcplan::verify
