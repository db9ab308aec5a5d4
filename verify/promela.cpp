// The Promela export (docs/semantics.md#16-the-promela-export-in-brief). The model is a generic
// scheduler over tables: the job's tasks and every recovery copy a run within the bound can insert
// (present from the start, activated by failures), formulas in prefix order with two dynamic node
// kinds (a restore gate: `& last` once the restore path is in; a correction: `t` read as `t | last`
// once the correct path is in, a choice decided for the correction), and choice points. Each step
// (an environment move, then the scheduler until nothing starts) is one d_step, so SPIN stores
// exactly the states the explorer hashes (plus the initial one).
#include <hrcplan/detail/graph.hpp>
#include <hrcplan/print.hpp>
#include <hrcplan/verify/spin.hpp>

#include "promela_scheduler.hpp"

#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <sstream>

namespace hrcplan::verify {

namespace {

enum FKind { F_TRUE = 0, F_REF = 1, F_AND = 2, F_OR = 3 };
enum FMode { M_PLAIN = 0, M_GATE = 1, M_CORR = 2 };

struct FNode {
    int kind = F_TRUE, ref = 0, end = 0, choice = 255, mode = M_PLAIN, cond = 0;
};

struct PNode {
    std::string name;
    TaskId origin = 0;
    int cond_kind =
        0; ///< 0 always; 1 restore copy (rest[serves] >= k); 2 correct copy (corr[serves])
    int serves = 0, k = 0;
    int root = 0;
};

struct Model {
    std::vector<PNode> nodes;
    std::vector<FNode> f;
    struct Choice {
        int owner = 0, at = 0, corr_of = -1;
    };
    std::vector<Choice> choices;
    std::vector<int> topo, scan;
};

struct Builder {
    const Job& job;
    int K;
    Model m;
    std::map<std::pair<TaskId, int>, std::vector<int>> restore_copy; // (t, k) -> node ids
    std::map<TaskId, std::vector<int>> correct_copy;

    bool correctable(TaskId t) const {
        return job.is_top_level(t) && job.correct_block(t) != no_block;
    }

    // Appends formula f (refs mapped by `map`) owned by `owner`; refs to a
    // correctable top-level task become correction nodes; `gates`: restore
    // copies' last tasks appended under `&` (for a top-level task with a restore path).
    int emit(FormulaView f, int owner, const std::function<int(TaskId)>& map,
             const std::vector<std::pair<int, int>>& gates) {
        int root = static_cast<int>(m.f.size());
        if (!gates.empty()) {
            m.f.push_back({F_AND, 0, 0, 255, M_PLAIN, 0});
            emit_node(f, owner, map);
            for (auto [last, cond] : gates)
                m.f.push_back({F_REF, last, static_cast<int>(m.f.size()) + 1, 255, M_GATE, cond});
            m.f[root].end = static_cast<int>(m.f.size());
            return root;
        }
        emit_node(f, owner, map);
        return root;
    }

    void emit_node(FormulaView f, int owner, const std::function<int(TaskId)>& map) {
        int at = static_cast<int>(m.f.size());
        switch (f.kind()) {
        case FormulaView::Kind::truth:
            m.f.push_back({F_TRUE, 0, at + 1, 255, M_PLAIN, 0});
            return;
        case FormulaView::Kind::ref: {
            int u = map(f.task());
            TaskId origin_u = m.nodes[u].origin;
            if (m.nodes[u].cond_kind == 0 && correctable(origin_u)) {
                // t, or t | last-correct once corrected: a choice of its own
                int c = static_cast<int>(m.choices.size());
                m.choices.push_back({owner, at, u});
                m.f.push_back({F_OR, 0, 0, c, M_CORR, u});
                m.f.push_back({F_REF, u, at + 2, 255, M_PLAIN, 0});
                const std::vector<int> exits = correct_exits(u);
                if (exits.size() > 1) {
                    const int conj = at + 2;
                    m.f.push_back({F_AND, 0, 0, 255, M_PLAIN, 0});
                    for (int e : exits)
                        m.f.push_back(
                            {F_REF, e, static_cast<int>(m.f.size()) + 1, 255, M_PLAIN, 0});
                    m.f[static_cast<std::size_t>(conj)].end = static_cast<int>(m.f.size());
                } else {
                    m.f.push_back({F_REF, exits.front(), at + 3, 255, M_PLAIN, 0});
                }
                m.f[at].end = static_cast<int>(m.f.size());
                return;
            }
            m.f.push_back({F_REF, u, at + 1, 255, M_PLAIN, 0});
            return;
        }
        case FormulaView::Kind::all:
        case FormulaView::Kind::any: {
            int c = 255;
            if (f.kind() == FormulaView::Kind::any) {
                c = static_cast<int>(m.choices.size());
                m.choices.push_back({owner, at, -1});
            }
            m.f.push_back({f.kind() == FormulaView::Kind::all ? F_AND : F_OR, 0, 0, c, M_PLAIN, 0});
            for (FormulaView op : f)
                emit_node(op, owner, map);
            m.f[at].end = static_cast<int>(m.f.size());
            return;
        }
        }
    }

    // copies a subtree (the served task's formula, for a correct path's tasks without precedence)
    int copy(int from, int owner) {
        int at = static_cast<int>(m.f.size());
        FNode n = m.f[from];
        int end = n.end;
        n.end = 0;
        if (n.kind == F_OR) {
            n.choice = static_cast<int>(m.choices.size());
            m.choices.push_back({owner, at, n.mode == M_CORR ? n.cond : -1});
        }
        m.f.push_back(n);
        if (n.kind == F_AND || n.kind == F_OR)
            for (int c = from + 1; c < end; c = m.f[c].end)
                copy(c, owner);
        m.f[at].end = static_cast<int>(m.f.size());
        return at;
    }

    // the copies of a block's exits (the served task waits for every one:
    // docs/semantics.md#9-recovery)
    std::vector<int> exits_of(BlockId b, const std::vector<int>& ids) const {
        std::vector<int> out;
        for (TaskId x : job.block_exits(b))
            out.push_back(ids.at(x - job.block(b).first));
        return out;
    }
    std::vector<int> correct_exits(int t) const {
        return exits_of(job.correct_block(static_cast<TaskId>(t)),
                        correct_copy.at(static_cast<TaskId>(t)));
    }

    std::vector<int> add_block(BlockId b, int served, int cond_kind, int k) {
        const Block& blk = job.block(b);
        std::vector<int> ids;
        for (TaskId x = blk.first; x < blk.first + blk.count; ++x) {
            PNode p;
            p.name = std::string(job.id(static_cast<TaskId>(served))) + "." +
                     std::string(to_string(blk.kind)) + std::to_string(k) + "." +
                     std::string(job.id(x));
            p.origin = x;
            p.cond_kind = cond_kind;
            p.serves = served;
            p.k = k;
            ids.push_back(static_cast<int>(m.nodes.size()));
            m.nodes.push_back(p);
        }
        return ids;
    }

    void build() {
        const std::size_t n = job.top_level_count();
        for (TaskId t = 0; t < n; ++t)
            m.nodes.push_back({std::string(job.id(t)), t, 0, 0, 0, 0});
        // every copy a run can insert: K restore paths, one correct path
        for (TaskId t = 0; t < n; ++t) {
            if (job.restore_block(t) != no_block)
                for (int k = 1; k <= K; ++k)
                    restore_copy[{t, k}] =
                        add_block(job.restore_block(t), static_cast<int>(t), 1, k);
            if (job.correct_block(t) != no_block)
                correct_copy[t] = add_block(job.correct_block(t), static_cast<int>(t), 2, 1);
        }
        // formulas: top-level tasks (with their restore gates), then the copies
        auto top = [](TaskId u) { return static_cast<int>(u); };
        for (TaskId t = 0; t < n; ++t) {
            std::vector<std::pair<int, int>> gates;
            for (int k = 1; k <= K && job.restore_block(t) != no_block; ++k)
                for (int e : exits_of(job.restore_block(t), restore_copy[{t, k}]))
                    gates.emplace_back(e, restore_copy[{t, k}].front());
            m.nodes[t].root = emit(job.precedence(t), static_cast<int>(t), top, gates);
        }
        auto block_formulas = [&](const std::vector<int>& ids, BlockId b, int first_from) {
            const Block& blk = job.block(b);
            for (std::size_t i = 0; i < ids.size(); ++i) {
                TaskId x = blk.first + static_cast<TaskId>(i);
                FormulaView f = job.precedence(x);
                if (f.kind() == FormulaView::Kind::truth && first_from >= 0)
                    m.nodes[ids[i]].root = copy(first_from, ids[i]);
                else
                    m.nodes[ids[i]].root =
                        emit(f, ids[i], [&](TaskId u) { return ids[u - blk.first]; }, {});
            }
        };
        for (auto& [key, ids] : restore_copy)
            block_formulas(ids, job.restore_block(key.first), -1);
        for (auto& [t, ids] : correct_copy)
            block_formulas(ids, job.correct_block(t), m.nodes[t].root);
        // scan order: copies just before the task they serve (restores in order, then the
        // correction)
        for (TaskId t = 0; t < n; ++t) {
            for (int k = 1; k <= K && job.restore_block(t) != no_block; ++k)
                for (int x : restore_copy[{t, k}])
                    m.scan.push_back(x);
            if (correct_copy.count(t))
                for (int x : correct_copy[t])
                    m.scan.push_back(x);
            m.scan.push_back(static_cast<int>(t));
        }
        // a topological order over every potential edge
        const int N = static_cast<int>(m.nodes.size());
        std::vector<std::set<int>> deps(static_cast<std::size_t>(N));
        for (int x = 0; x < N; ++x) {
            int r = m.nodes[static_cast<std::size_t>(x)].root;
            for (int i = r; i < m.f[static_cast<std::size_t>(r)].end; ++i)
                if (m.f[static_cast<std::size_t>(i)].kind == F_REF)
                    deps[static_cast<std::size_t>(x)].insert(m.f[static_cast<std::size_t>(i)].ref);
        }
        // depth-first post-order with an explicit stack (deep chains)
        std::vector<int> state(static_cast<std::size_t>(N), 0);
        for (int root = 0; root < N; ++root) {
            if (state[static_cast<std::size_t>(root)])
                continue;
            std::vector<std::pair<int, std::set<int>::const_iterator>> stack;
            state[static_cast<std::size_t>(root)] = 1;
            stack.emplace_back(root, deps[static_cast<std::size_t>(root)].begin());
            while (!stack.empty()) {
                auto& [x, it] = stack.back();
                if (it == deps[static_cast<std::size_t>(x)].end()) {
                    m.topo.push_back(x);
                    stack.pop_back();
                    continue;
                }
                int u = *it++;
                if (!state[static_cast<std::size_t>(u)]) {
                    state[static_cast<std::size_t>(u)] = 1;
                    stack.emplace_back(u, deps[static_cast<std::size_t>(u)].begin());
                }
            }
        }
    }
};

} // namespace

std::optional<std::string> promela_unsupported(const Job& job, int max_failures) {
    for (BlockId b = 0; b < job.block_count(); ++b) {
        const Block& blk = job.block(b);
        if (!job.is_top_level(blk.owner))
            return "a recovery block inside a recovery block (" + job.qualified_id(blk.owner) +
                   "): the Promela model covers one level of recovery";
    }
    if (job.resource_count() > 30)
        return "more than 30 resources";
    if (job.actor_count() > 30)
        return "more than 30 actors";
    if (max_failures > 8)
        return "more than 8 failures";
    return std::nullopt;
}

std::string export_promela(const Job& job, const PromelaOptions& options) {
    Builder b{job, options.max_failures, {}, {}, {}};
    b.build();
    const Model& m = b.m;
    std::vector<Scenario> space = options.scenario ? std::vector<Scenario>{*options.scenario}
                                  : !options.scenarios.empty() ? options.scenarios
                                                               : scenario_space(job, 4096);
    const std::size_t N = m.nodes.size(), F = m.f.size(),
                      C = std::max<std::size_t>(1, m.choices.size());
    const std::size_t A = job.actor_count(), n = job.top_level_count();
    std::ostringstream o;
    o << "/* hrcplan export --format promela: job \"" << job.name()
      << "\", failure bound K = " << options.max_failures
      << (options.actor_loss ? ", optional actors may be lost" : "") << ".\n"
      << "   Generated; the scheduler of docs/semantics.md#16-the-promela-export-in-brief\n"
      << "   over the tables below.\n"
      << "   Nodes:";
    for (std::size_t x = 0; x < N; ++x)
        o << (x % 6 == 0 ? "\n    " : " ") << x << "=" << m.nodes[x].name;
    o << "\n   Scenarios:";
    for (std::size_t i = 0; i < space.size(); ++i)
        o << "\n    " << i << "=" << describe(job, space[i]);
    o << " */\n\n";
    o << "#define N " << N << "\n#define F " << F << "\n#define C " << C << "\n#define A " << A
      << "\n#define NTOP " << n << "\n#define K " << options.max_failures << "\n#define FINAL "
      << job.final_task() << "\n#define LOSS " << (options.actor_loss ? 1 : 0) << "\n#define NSC "
      << space.size() << "\n";
    // the real choice points (C is at least 1: Promela has no empty arrays)
    o << "#define NCH " << m.choices.size() << "\n";
    // the goals (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals): the
    // final task, or the exits of its correction
    std::vector<int> final_exits;
    if (job.correct_block(job.final_task()) != no_block)
        final_exits = b.correct_exits(static_cast<int>(job.final_task()));
    auto all_of_exits = [&](const std::string& pre, const std::string& post) {
        std::string t;
        for (int e : final_exits)
            t += " && " + pre + std::to_string(e) + post;
        return t;
    };
    if (final_exits.empty()) {
        o << "#define GOAL_ACH (ach[FINAL])\n#define GOAL_DONE (st[FINAL] == 2)\n";
    } else {
        o << "#define GOAL_ACH ((!corr[FINAL] && ach[FINAL]) || (corr[FINAL]"
          << all_of_exits("ach[", "]") << "))\n"
          << "#define GOAL_DONE (st[FINAL] == 2 || (corr[FINAL]" << all_of_exits("st[", "] == 2")
          << "))\n";
    }
    // (before the status names are defined: 0 pending, 1 running)
    o << "inline goals_needed() {\n  need[FINAL] = (st[FINAL] == 0); use[FINAL] = (st[FINAL] == 1)";
    for (int e : final_exits)
        o << ";\n  if :: corr[FINAL] -> need[" << e << "] = (st[" << e << "] == 0); use[" << e
          << "] = (st[" << e << "] == 1) :: else -> skip fi";
    o << "\n}\n";
    o << "#define BUDGET ((failures - lostf";
    for (ActorId a = 0; a < A; ++a)
        if (job.actor(a).optional)
            o << " + (start_present[" << a << "] && !present[" << a << "])";
    o << ") < K)\n\n";
    o << promela_scheduler; // verify/scheduler.pml, embedded at build time
    // the tables, in d_steps of bounded size (SPIN bounds a d_step) inside one atomic,
    // whose inner states are not stored
    std::ostringstream tables;

    for (std::size_t i = 0; i < F; ++i) {
        const FNode& f = m.f[i];
        tables << "    fk[" << i << "] = " << f.kind << "; fref[" << i << "] = " << f.ref
               << "; fend[" << i << "] = " << f.end << "; fch[" << i << "] = " << f.choice
               << "; fmode[" << i << "] = " << f.mode << "; fcond[" << i << "] = " << f.cond
               << ";\n";
    }
    for (std::size_t x = 0; x < N; ++x) {
        const PNode& p = m.nodes[x];
        Who w = job.who(p.origin);
        std::uint32_t res = 0;
        for (ResourceId r : job.resources(p.origin))
            res |= 1u << r;
        tables << "    froot[" << x << "] = " << p.root << "; condk[" << x << "] = " << p.cond_kind
               << "; serves[" << x << "] = " << p.serves << "; copyk[" << x << "] = " << p.k
               << "; who_kind[" << x << "] = "
               << (w.kind == Who::Kind::actor       ? 0
                   : w.kind == Who::Kind::any_human ? 1
                                                    : 2)
               << "; who_actor[" << x << "] = " << w.actor << "; tlevel[" << x
               << "] = " << (job.is_human_task(p.origin) ? job.level(p.origin) : 0) << "; retries["
               << x << "] = " << job.retries(p.origin) << "; tres[" << x << "] = " << res
               << "; has_restore[" << x
               << "] = " << (p.cond_kind == 0 && job.restore_block(p.origin) != no_block)
               << "; has_correct[" << x
               << "] = " << (p.cond_kind == 0 && job.correct_block(p.origin) != no_block)
               << "; human_task[" << x << "] = " << job.is_human_task(p.origin) << "; topo[" << x
               << "] = " << m.topo[x] << "; scan[" << x << "] = " << m.scan[x] << ";\n";
    }
    for (std::size_t c = 0; c < m.choices.size(); ++c)
        tables << "    chowner[" << c << "] = " << m.choices[c].owner << "; chat[" << c
               << "] = " << m.choices[c].at << "; chcorr[" << c
               << "] = " << (m.choices[c].corr_of < 0 ? 255 : m.choices[c].corr_of) << ";\n";
    if (m.choices.empty())
        tables << "    chowner[0] = 0; chat[0] = 0; chcorr[0] = 255;\n";
    for (ActorId a = 0; a < A; ++a)
        tables << "    a_human[" << a << "] = " << (job.actor(a).kind == ActorKind::human)
               << "; a_optional[" << a << "] = " << job.actor(a).optional << ";\n";
    for (std::size_t i = 0; i < space.size(); ++i)
        for (ActorId a = 0; a < A; ++a)
            tables << "    sc_present[" << i * A + a << "] = " << space[i].present[a]
                   << "; sc_level[" << i * A + a << "] = " << space[i].level[a] << ";\n";
    o << "active proctype cell() {\n  atomic {\n  d_step {\n    skip;\n";
    {
        std::istringstream lines(tables.str());
        std::string line;
        int count = 0;
        while (std::getline(lines, line)) {
            o << line << "\n";
            // SPIN bounds a d_step's statements: a new one every 600 or so
            count += static_cast<int>(std::count(line.begin(), line.end(), ';'));
            if (count >= 600) {
                count = 0;
                o << "    skip\n  };\n  d_step {\n    skip;\n";
            }
        }
    }
    o << "    skip\n  }\n  };\n";
    o << R"PML(  /* the environment: the scenario first, then one move per step */
  /* when the run has ended no move is enabled, and the process rests at a valid end state */
end:
  do
  :: atomic {
       if
)PML";
    for (std::size_t i = 0; i < space.size(); ++i)
        o << "       :: !started -> mv = 9; mx = " << i << "\n";
    for (std::size_t x = 0; x < N; ++x) {
        const std::string X = std::to_string(x);
        o << "       :: started && st[" << X << "] == RUNNING -> mv = 1; mx = " << X << "\n";
        o << "       :: started && st[" << X << "] == RUNNING && fails[" << X << "] < retries[" << X
          << "] && BUDGET -> mv = 2; mx = " << X << "\n";
        o << "       :: started && st[" << X << "] == RUNNING && nrok[" << X
          << "] && BUDGET -> mv = 3; mx = " << X << "\n";
    }
    if (options.actor_loss)
        for (ActorId a = 0; a < A; ++a)
            if (job.actor(a).optional)
                o << "       :: started && !ended && present[" << a
                  << "] && BUDGET -> mv = 4; mx = " << a << "\n";
    o << R"PML(       fi;
       d_step { skip; step(); skip }
     }
  od
}

/* I2, I6, I7 as LTL (pan -a -f -N name) */
ltl recovery    { [] !i2bad }
ltl termination { <> ended }
ltl resilience  { <> fin }
)PML";
    return o.str();
}

} // namespace hrcplan::verify
