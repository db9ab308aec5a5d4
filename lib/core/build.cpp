// build_job: validation of a JobSpec and construction of the Job value.
#include <hrcplan/detail/job_data.hpp>
#include <hrcplan/job.hpp>

#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/graph/strong_components.hpp>
#include <boost/graph/topological_sort.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <unordered_map>

namespace hrcplan {
namespace {

constexpr int max_level_value = 100;
constexpr int max_retries = 100;
constexpr double max_duration = 1e9;

using Graph = boost::compressed_sparse_row_graph<boost::directedS>;

struct PendingTask {
    const TaskSpec* spec = nullptr;
    BlockId block = no_block;
    std::string qualified; ///< for messages
};

/// Task ids of one scope: open addressing over (hash, id), no allocation per
/// entry. A job of 100,000 tasks spends a third of its validation in a node-based
/// map otherwise.
class IdTable {
  public:
    void reserve(std::size_t n) {
        std::size_t cap = 16;
        while (cap < 2 * n)
            cap <<= 1;
        slots_.assign(cap, Slot{});
    }
    /// Inserts `id` -> `value` unless it is there; returns the value it has.
    std::pair<TaskId, bool> try_emplace(std::string_view id, TaskId value) {
        if (2 * (size_ + 1) > slots_.size())
            grow();
        std::uint32_t h = hash(id);
        Slot& s = probe(id, h);
        if (s.used)
            return {s.value, false};
        s = Slot{id, value, h, true};
        ++size_;
        return {value, true};
    }
    [[nodiscard]] std::optional<TaskId> find(std::string_view id) const {
        if (slots_.empty())
            return std::nullopt;
        const Slot& s = const_cast<IdTable*>(this)->probe(id, hash(id));
        return s.used ? std::optional<TaskId>(s.value) : std::nullopt;
    }

  private:
    struct Slot {
        std::string_view id;
        TaskId value = 0;
        std::uint32_t hash = 0;
        bool used = false;
    };
    static std::uint32_t hash(std::string_view s) noexcept { // FNV-1a
        std::uint32_t h = 2166136261u;
        for (char c : s)
            h = (h ^ static_cast<unsigned char>(c)) * 16777619u;
        return h;
    }
    Slot& probe(std::string_view id, std::uint32_t h) {
        std::size_t mask = slots_.size() - 1;
        for (std::size_t i = h & mask;; i = (i + 1) & mask)
            if (!slots_[i].used || (slots_[i].hash == h && slots_[i].id == id))
                return slots_[i];
    }
    void grow() {
        std::vector<Slot> old = std::move(slots_);
        reserve(std::max<std::size_t>(16, old.size()));
        size_ = 0;
        for (const Slot& s : old)
            if (s.used)
                try_emplace(s.id, s.value);
    }
    std::vector<Slot> slots_;
    std::size_t size_ = 0;
};

/// A name space of tasks: the top level, or one recovery block.
struct Scope {
    IdTable ids;
    TaskId first = 0;
    std::uint32_t count = 0;
    BlockId block = no_block;
};

class JobAssembler {
  public:
    JobAssembler(const JobSpec& spec, Diagnostics& diag) : spec_(spec), diag_(diag) {}

    std::optional<Job> run() {
        data_.name = spec_.name;
        data_.pos = spec_.pos;
        data_.header_comments = {0, spec_.comments, spec_.trailing_comment};
        data_.end_comments = spec_.end_comments;
        data_.formulas.push_back(FormulaNode{}); // node 0: the shared `true`
        data_.tasks.reserve(spec_.tasks.size());
        data_.task_pos.reserve(spec_.tasks.size());
        data_.formulas.reserve(spec_.tasks.size() * 3);
        refs_.reserve(spec_.tasks.size() * 2);
        std::size_t chars = 0;
        for (const auto& t : spec_.tasks)
            chars += t.id.size() + t.description.size();
        data_.strings.reserve(chars);
        collect_actors();
        collect_tasks();
        for (TaskId t = 0; t < tasks_.size(); ++t)
            resolve_task(t);
        check_final();
        for (const auto& scope : scopes_)
            check_cycles(scope);
        if (diag_.has_errors())
            return std::nullopt;
        finish();
        return detail::make_job(std::make_shared<const detail::JobData>(std::move(data_)));
    }

  private:
    void collect_actors() {
        std::unordered_map<std::string_view, const ActorSpec*> seen;
        for (const auto& a : spec_.actors) {
            if (auto it = seen.find(a.name); it != seen.end()) {
                diag_.error("duplicate-actor",
                            "actor '" + a.name + "' is declared twice" + first_at(it->second->pos),
                            a.pos);
                continue;
            }
            seen.emplace(a.name, &a);
            Actor actor;
            actor.name = a.name;
            actor.kind = a.kind;
            actor.optional = a.optional;
            actor.pos = a.pos;
            if (a.levels) {
                auto [lo, hi] = *a.levels;
                SourcePos p = a.levels_pos.known() ? a.levels_pos : a.pos;
                if (a.kind == ActorKind::robot) {
                    diag_.error("bad-levels",
                                "robot " + a.name + " cannot have levels (only humans do)", p);
                } else if (lo < 1) {
                    diag_.error("bad-levels",
                                "levels of " + a.name + " must start at 1 or above, not " +
                                    std::to_string(lo),
                                p);
                } else if (lo > hi) {
                    diag_.error("bad-levels",
                                "levels " + std::to_string(lo) + ".." + std::to_string(hi) +
                                    " of " + a.name +
                                    " are empty: the lower bound is above the upper",
                                p);
                } else if (hi > max_level_value) {
                    diag_.error("bad-levels",
                                "levels of " + a.name + " go up to " + std::to_string(hi) +
                                    "; at most " + std::to_string(max_level_value) +
                                    " is supported",
                                p);
                } else {
                    actor.min_level = lo;
                    actor.max_level = hi;
                }
            }
            if (!a.comments.empty() || !a.trailing_comment.empty())
                data_.actor_comments.push_back({static_cast<std::uint32_t>(data_.actors.size()),
                                                a.comments, a.trailing_comment});
            actor_ids_.emplace(a.name, static_cast<ActorId>(data_.actors.size()));
            data_.actors.push_back(std::move(actor));
        }
    }

    static std::string first_at(SourcePos p) {
        if (!p.known())
            return "";
        return " (first at " + std::to_string(p.line) + ":" + std::to_string(p.column) + ")";
    }

    // Adds the tasks of one scope; returns the scope's index.
    void add_scope(const std::vector<TaskSpec>& specs, BlockId block, const std::string& prefix) {
        Scope scope;
        scope.ids.reserve(specs.size());
        tasks_.reserve(tasks_.size() + specs.size());
        scope.first = static_cast<TaskId>(tasks_.size());
        scope.block = block;
        for (const auto& ts : specs) {
            auto [first, fresh] = scope.ids.try_emplace(ts.id, static_cast<TaskId>(tasks_.size()));
            if (!fresh) {
                const char* where_text = block == no_block ? "" : " in this block";
                diag_.error("duplicate-id",
                            "task id '" + ts.id + "' is defined twice" + where_text +
                                first_at(tasks_[first].spec->pos),
                            ts.pos);
                continue;
            }
            tasks_.push_back({&ts, block, prefix + ts.id});
        }
        scope.count = static_cast<std::uint32_t>(tasks_.size() - scope.first);
        scopes_.push_back(std::move(scope));
    }

    void collect_tasks() {
        add_scope(spec_.tasks, no_block, "");
        data_.top_level = static_cast<std::uint32_t>(tasks_.size());
        data_.tasks.resize(tasks_.size());
        // Recovery blocks, breadth first: deterministic ids after the top level.
        std::deque<std::pair<TaskId, BlockKind>> queue;
        auto enqueue = [&](TaskId owner) {
            const TaskSpec& s = *tasks_[owner].spec;
            if (s.has_recovery && !s.restore && !s.correct)
                diag_.error("empty-recovery",
                            "the recovery section of " + tasks_[owner].qualified +
                                " has neither restore nor correct",
                            s.pos);
            if (s.restore)
                queue.emplace_back(owner, BlockKind::restore);
            if (s.correct)
                queue.emplace_back(owner, BlockKind::correct);
        };
        for (TaskId t = 0; t < data_.top_level; ++t)
            enqueue(t);
        while (!queue.empty()) {
            auto [owner, kind] = queue.front();
            queue.pop_front();
            const TaskSpec& s = *tasks_[owner].spec;
            const auto& specs = kind == BlockKind::restore ? *s.restore : *s.correct;
            if (specs.empty()) {
                diag_.error("empty-recovery",
                            "the " + std::string(to_string(kind)) + " block of " +
                                tasks_[owner].qualified + " has no task",
                            s.pos);
                continue;
            }
            auto b = static_cast<BlockId>(data_.blocks.size());
            std::size_t before = tasks_.size();
            add_scope(specs, b, tasks_[owner].qualified + "." + std::string(to_string(kind)) + ".");
            data_.blocks.push_back(Block{static_cast<TaskId>(before),
                                         static_cast<std::uint32_t>(tasks_.size() - before), owner,
                                         kind});
            data_.tasks.resize(tasks_.size());
            (kind == BlockKind::restore ? data_.tasks[owner].restore : data_.tasks[owner].correct) =
                b;
            for (std::size_t t = before; t < tasks_.size(); ++t)
                enqueue(static_cast<TaskId>(t));
        }
    }

    std::uint32_t intern(std::string_view s) {
        auto off = static_cast<std::uint32_t>(data_.strings.size());
        data_.strings.append(s);
        return off;
    }

    const Scope& scope_of(TaskId t) const {
        for (const auto& s : scopes_)
            if (t >= s.first && t < s.first + s.count)
                return s;
        return scopes_.front();
    }

    void resolve_task(TaskId t) {
        const PendingTask& pending = tasks_[t];
        const TaskSpec& s = *pending.spec;
        detail::TaskRecord& r = data_.tasks[t];
        r.block = pending.block;
        r.id_off = intern(s.id);
        r.id_len = static_cast<std::uint32_t>(s.id.size());
        r.desc_off = intern(s.description);
        r.desc_len = static_cast<std::uint32_t>(s.description.size());
        data_.task_pos.push_back(s.pos);
        if (pending.block == no_block && (!s.comments.empty() || !s.trailing_comment.empty()))
            data_.task_comments.push_back({t, s.comments, s.trailing_comment});
        resolve_who(t, s, r);
        resolve_level(t, s, r);
        if (s.duration) {
            double d = *s.duration;
            if (!std::isfinite(d) || d < 0 || d > max_duration)
                diag_.error("bad-duration",
                            "duration of " + pending.qualified + " must be between 0 and 1e9",
                            s.duration_pos);
            else
                r.duration = d;
        }
        if (s.retries) {
            if (*s.retries < 0 || *s.retries > max_retries)
                diag_.error("bad-retries",
                            "retries of " + pending.qualified + " must be between 0 and " +
                                std::to_string(max_retries),
                            s.retries_pos);
            else
                r.retries = static_cast<std::uint16_t>(*s.retries);
        }
        r.res_off = static_cast<std::uint32_t>(data_.resource_refs.size());
        for (const auto& name : s.uses) {
            auto [it, inserted] =
                resource_ids_.try_emplace(name, static_cast<ResourceId>(data_.resources.size()));
            if (inserted)
                data_.resources.push_back(name);
            auto begin = data_.resource_refs.begin() + r.res_off;
            if (std::find(begin, data_.resource_refs.end(), it->second) !=
                data_.resource_refs.end()) {
                diag_.error("duplicate-resource", pending.qualified + " uses '" + name + "' twice",
                            s.uses_pos);
                continue;
            }
            data_.resource_refs.push_back(it->second);
        }
        r.res_count = static_cast<std::uint16_t>(data_.resource_refs.size() - r.res_off);
        if (s.final && pending.block != no_block)
            diag_.error("final-in-block", "recovery task " + pending.qualified + " cannot be final",
                        s.final_pos);
        if (s.after) {
            if (depth(*s.after) > max_formula_depth) {
                diag_.error("formula-depth",
                            "precedence of " + pending.qualified + " nests deeper than " +
                                std::to_string(max_formula_depth) + " levels",
                            s.after->pos);
                r.formula = 0;
            } else {
                r.formula = static_cast<std::uint32_t>(data_.formulas.size());
                emit(*s.after, t, scope_of(t), FormulaSpec::Kind::truth);
                if (data_.formulas.size() == r.formula + 1 &&
                    data_.formulas.back().kind() == FormulaNode::Kind::truth) {
                    data_.formulas.pop_back(); // `after true` is `true`
                    r.formula = 0;
                }
            }
        }
    }

    static int depth(const FormulaSpec& f) {
        int d = 0;
        for (const auto& op : f.operands)
            d = std::max(d, depth(op));
        return d + 1;
    }

    void resolve_who(TaskId t, const TaskSpec& s, detail::TaskRecord& r) {
        const PendingTask& pending = tasks_[t];
        if (s.who.any) {
            r.who.kind =
                s.who.kind == ActorKind::human ? Who::Kind::any_human : Who::Kind::any_robot;
            bool some = std::any_of(data_.actors.begin(), data_.actors.end(),
                                    [&](const Actor& a) { return a.kind == s.who.kind; });
            if (!some)
                diag_.error("undeclared-actor",
                            pending.qualified + " is done by any " +
                                std::string(to_string(s.who.kind)) + ", but no " +
                                std::string(to_string(s.who.kind)) + " is declared",
                            s.who.pos);
            return;
        }
        r.who.kind = Who::Kind::actor;
        auto it = actor_ids_.find(s.who.actor);
        if (it == actor_ids_.end()) {
            diag_.error("undeclared-actor",
                        pending.qualified + " is done by '" + s.who.actor +
                            "', which is not a declared actor",
                        s.who.pos);
            return;
        }
        r.who.actor = it->second;
    }

    void resolve_level(TaskId t, const TaskSpec& s, detail::TaskRecord& r) {
        if (!s.level)
            return;
        const PendingTask& pending = tasks_[t];
        int level = *s.level;
        SourcePos p = s.level_pos;
        if (level < 1 || level > max_level_value) {
            diag_.error("level-range",
                        "level of " + pending.qualified + " must be between 1 and " +
                            std::to_string(max_level_value) + ", not " + std::to_string(level),
                        p);
            return;
        }
        r.level = static_cast<std::uint16_t>(level);
        bool robot = s.who.any
                         ? s.who.kind == ActorKind::robot
                         : (actor_ids_.count(s.who.actor) &&
                            data_.actors[actor_ids_.at(s.who.actor)].kind == ActorKind::robot);
        if (robot) {
            diag_.warning("robot-level",
                          "level " + std::to_string(level) + " on robot task " + pending.qualified +
                              " has no effect (levels are for humans)",
                          p);
            return;
        }
        if (s.who.any) {
            int best = 0;
            for (const auto& a : data_.actors)
                if (a.kind == ActorKind::human)
                    best = std::max(best, a.max_level);
            if (best > 0 && level > best)
                diag_.error("level-range",
                            pending.qualified + " needs level " + std::to_string(level) +
                                ", but no human is declared with levels that high (highest: " +
                                std::to_string(best) + ")",
                            p);
            return;
        }
        auto it = actor_ids_.find(s.who.actor);
        if (it == actor_ids_.end())
            return;
        const Actor& a = data_.actors[it->second];
        if (level > a.max_level)
            diag_.error("level-range",
                        pending.qualified + " needs level " + std::to_string(level) + ", but " +
                            a.name + "'s levels are " + std::to_string(a.min_level) + ".." +
                            std::to_string(a.max_level),
                        p);
    }

    // Appends the nodes of f, flattening nested same operators so that the stored
    // formula is canonical whichever way the spec was written.
    void emit(const FormulaSpec& f, TaskId owner, const Scope& scope, FormulaSpec::Kind parent) {
        using K = FormulaSpec::Kind;
        switch (f.kind) {
        case K::truth:
            data_.formulas.push_back(FormulaNode::make(FormulaNode::Kind::truth, 0));
            return;
        case K::ref: {
            auto found = scope.ids.find(f.id);
            TaskId target = 0;
            if (!found) {
                report_unknown(f, owner, scope);
            } else {
                target = *found;
                refs_.emplace_back(owner, target, f.pos);
            }
            data_.formulas.push_back(FormulaNode::make(FormulaNode::Kind::ref, target));
            return;
        }
        case K::all:
        case K::any: {
            if (f.operands.empty()) {
                diag_.error("empty-formula",
                            "empty " + std::string(f.kind == K::all ? "&" : "|") +
                                " in the precedence of " + tasks_[owner].qualified,
                            f.pos);
                data_.formulas.push_back(FormulaNode{});
                return;
            }
            if (f.operands.size() == 1) {
                emit(f.operands.front(), owner, scope, parent);
                return;
            }
            if (parent == f.kind) { // flatten into the parent
                for (const auto& op : f.operands)
                    emit(op, owner, scope, f.kind);
                return;
            }
            auto at = data_.formulas.size();
            data_.formulas.emplace_back();
            for (const auto& op : f.operands)
                emit(op, owner, scope, f.kind);
            auto size = static_cast<std::uint32_t>(data_.formulas.size() - at);
            data_.formulas[at] = FormulaNode::make(
                f.kind == K::all ? FormulaNode::Kind::all : FormulaNode::Kind::any, size);
            return;
        }
        }
    }

    void report_unknown(const FormulaSpec& f, TaskId owner, const Scope& scope) {
        const std::string& who = tasks_[owner].qualified;
        if (scope.block == no_block) {
            diag_.error("unknown-task", "unknown task '" + f.id + "' in the precedence of " + who,
                        f.pos);
            return;
        }
        bool top = scopes_.front().ids.find(f.id).has_value();
        const Block& b = data_.blocks.at(scope.block);
        std::string block_name =
            std::string(to_string(b.kind)) + " block of " + tasks_[b.owner].qualified;
        diag_.error("recovery-ref",
                    "'" + f.id + "' is not a task of the " + block_name +
                        (top ? " (recovery tasks may name only tasks of their own block)" : ""),
                    f.pos);
    }

    void check_final() {
        std::vector<TaskId> finals;
        for (TaskId t = 0; t < data_.top_level; ++t)
            if (tasks_[t].spec->final)
                finals.push_back(t);
        if (finals.empty()) {
            // a `final` on a task dropped as a duplicate id: that error says it all
            const bool dropped = std::any_of(spec_.tasks.begin(), spec_.tasks.end(),
                                             [](const TaskSpec& t) { return t.final; });
            if (data_.top_level == 0)
                diag_.error("no-final", "the job has no task", spec_.pos);
            else if (!dropped)
                diag_.error("no-final", "no task is marked final: exactly one must be", spec_.pos);
            return;
        }
        data_.final = finals.front();
        for (std::size_t i = 1; i < finals.size(); ++i) {
            const TaskSpec& s = *tasks_[finals[i]].spec;
            diag_.error("several-finals",
                        s.id + " is marked final, but " + tasks_[finals.front()].spec->id +
                            " already is: exactly one task is final",
                        s.final_pos.known() ? s.final_pos : s.pos);
        }
    }

    // The dependency graph of one scope (edge: task -> a task its precedence
    // names), local vertex numbers, as one compressed sparse row graph.
    Graph scope_graph(const Scope& scope) const {
        std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
        for (const auto& [from, to, pos] : refs_)
            if (from >= scope.first && from < scope.first + scope.count)
                edges.emplace_back(from - scope.first, to - scope.first);
        return Graph(boost::edges_are_unsorted_multi_pass, edges.begin(), edges.end(), scope.count);
    }

    SourcePos ref_pos(TaskId from, TaskId to) const {
        for (const auto& [f, t, pos] : refs_)
            if (f == from && t == to)
                return pos;
        return tasks_[from].spec->pos;
    }

    // One error per strongly connected component with a cycle, naming the shortest
    // cycle through its first task in definition order.
    void check_cycles(const Scope& scope) {
        if (scope.count == 0)
            return;
        Graph g = scope_graph(scope);
        std::vector<int> component(scope.count);
        int n =
            boost::strong_components(g, boost::make_iterator_property_map(
                                            component.begin(), boost::get(boost::vertex_index, g)));
        std::vector<int> size(static_cast<std::size_t>(n), 0);
        for (int c : component)
            ++size[static_cast<std::size_t>(c)];
        std::vector<bool> reported(static_cast<std::size_t>(n), false);
        for (std::uint32_t v = 0; v < scope.count; ++v) {
            auto c = static_cast<std::size_t>(component[v]);
            if (reported[c])
                continue;
            bool self = false;
            for (auto [w, e] = boost::adjacent_vertices(Graph::vertex_descriptor{v}, g); w != e;
                 ++w)
                self = self || *w == v;
            if (size[c] < 2 && !self)
                continue;
            reported[c] = true;
            report_cycle(scope, v, g, component);
        }
    }

    void report_cycle(const Scope& scope, std::uint32_t start, const Graph& g,
                      const std::vector<int>& component) {
        // BFS from start back to start inside its component.
        std::vector<std::uint32_t> parent(scope.count, no_task);
        std::deque<std::uint32_t> queue{start};
        std::uint32_t last = no_task;
        while (!queue.empty() && last == no_task) {
            std::uint32_t v = queue.front();
            queue.pop_front();
            for (auto [it, e] = boost::adjacent_vertices(Graph::vertex_descriptor{v}, g); it != e;
                 ++it) {
                auto w = static_cast<std::uint32_t>(*it);
                if (component[w] != component[start])
                    continue;
                if (w == start) {
                    last = v;
                    break;
                }
                if (parent[w] == no_task) {
                    parent[w] = v;
                    queue.push_back(w);
                }
            }
        }
        std::vector<std::uint32_t> path; // start ... last
        for (std::uint32_t v = last; v != start; v = parent[v])
            path.push_back(v);
        path.push_back(start);
        std::reverse(path.begin(), path.end());
        std::string text;
        for (auto v : path)
            text += tasks_[scope.first + v].spec->id + " after ";
        text += tasks_[scope.first + start].spec->id;
        std::uint32_t next = path.size() > 1 ? path[1] : start;
        diag_.error("cycle", "precedence cycle: " + text,
                    ref_pos(scope.first + start, scope.first + next));
    }

    void finish() {
        const auto n = data_.top_level;
        // topological order of the top level (dependencies first)
        Graph g = scope_graph(scopes_.front());
        data_.topo.reserve(n);
        boost::topological_sort(g, std::back_inserter(data_.topo));
        // dependents, CSR, each once, in definition order
        std::vector<std::uint32_t> count(n + 1, 0);
        std::vector<TaskId> last_seen(n, no_task);
        std::vector<std::pair<TaskId, TaskId>> edges; // (dependency, dependent)
        for (const auto& [from, to, pos] : refs_) {
            if (from >= n || last_seen[to] == from)
                continue;
            last_seen[to] = from;
            edges.emplace_back(to, from);
        }
        for (auto [u, t] : edges)
            ++count[u + 1];
        for (std::size_t i = 1; i <= n; ++i)
            count[i] += count[i - 1];
        data_.dependents_off = count;
        data_.dependents.resize(edges.size());
        std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
        // edges come in increasing dependent order (refs_ is in task order), so the
        // fill below keeps each list in definition order
        for (auto [u, t] : edges)
            data_.dependents[fill[u]++] = t;
        // sorted index by id
        std::vector<std::pair<std::string_view, TaskId>> keyed(n);
        for (TaskId t = 0; t < n; ++t)
            keyed[t] = {data_.str(data_.tasks[t].id_off, data_.tasks[t].id_len), t};
        std::sort(keyed.begin(), keyed.end());
        data_.by_id.resize(n);
        for (TaskId t = 0; t < n; ++t)
            data_.by_id[t] = keyed[t].second;
        data_.strings.shrink_to_fit();
        data_.formulas.shrink_to_fit();
        data_.tasks.shrink_to_fit();
        data_.task_pos.shrink_to_fit();
        data_.resource_refs.shrink_to_fit();
    }

    const JobSpec& spec_;
    Diagnostics& diag_;
    detail::JobData data_;
    std::unordered_map<std::string_view, ActorId> actor_ids_;
    std::unordered_map<std::string, ResourceId> resource_ids_;
    std::vector<PendingTask> tasks_;
    std::vector<Scope> scopes_;
    std::vector<std::tuple<TaskId, TaskId, SourcePos>> refs_; // (task, referenced, where)
};

} // namespace

std::optional<Job> build_job(const JobSpec& spec, Diagnostics& diagnostics) {
    return JobAssembler(spec, diagnostics).run();
}

} // namespace hrcplan
