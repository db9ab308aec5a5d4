// The Promela export (SEMANTICS.md section 9). The model is a generic scheduler
// over tables: the job's tasks and every recovery copy a run within the bound can
// insert (present from the start, activated by failures), formulas in prefix
// order with two dynamic node kinds (a restore gate: `& last` once the restore
// path is in; a correction: `t` read as `t | last` once the correct path is in,
// a choice decided for the correction), and choice points. Each step (an
// environment move, then the scheduler until nothing starts) is one d_step, so
// SPIN stores exactly the states the explorer hashes (plus the initial one).
#include <hrcplan/detail/graph.hpp>
#include <hrcplan/print.hpp>
#include <hrcplan/verify/spin.hpp>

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
    int cond_kind = 0; ///< 0 always; 1 restore copy (rest[serves] >= k); 2 correct copy (corr[serves])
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

    bool correctable(TaskId t) const { return job.is_top_level(t) && job.correct_block(t) != no_block; }

    // Appends formula f (refs mapped by `map`) owned by `owner`; refs to a
    // correctable top-level task become correction nodes; `gates`: restore
    // copies' last tasks appended under `&` (for a top-level task with a restore path).
    int emit(FormulaView f, int owner, const std::function<int(TaskId)>& map, const std::vector<std::pair<int, int>>& gates) {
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
                        m.f.push_back({F_REF, e, static_cast<int>(m.f.size()) + 1, 255, M_PLAIN, 0});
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

    // the copies of a block's exits (SEMANTICS.md 5: the served task waits for every one)
    std::vector<int> exits_of(BlockId b, const std::vector<int>& ids) const {
        std::vector<int> out;
        for (TaskId x : job.block_exits(b))
            out.push_back(ids.at(x - job.block(b).first));
        return out;
    }
    std::vector<int> correct_exits(int t) const {
        return exits_of(job.correct_block(static_cast<TaskId>(t)), correct_copy.at(static_cast<TaskId>(t)));
    }

    std::vector<int> add_block(BlockId b, int served, int cond_kind, int k) {
        const Block& blk = job.block(b);
        std::vector<int> ids;
        for (TaskId x = blk.first; x < blk.first + blk.count; ++x) {
            PNode p;
            p.name = std::string(job.id(static_cast<TaskId>(served))) + "." + std::string(to_string(blk.kind)) +
                     std::to_string(k) + "." + std::string(job.id(x));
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
                    restore_copy[{t, k}] = add_block(job.restore_block(t), static_cast<int>(t), 1, k);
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
        // scan order: copies just before the task they serve (restores in order, then the correction)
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
    std::vector<Scenario> space =
        options.scenario            ? std::vector<Scenario>{*options.scenario}
        : !options.scenarios.empty() ? options.scenarios
                                     : scenario_space(job, 4096);
    const std::size_t N = m.nodes.size(), F = m.f.size(), C = std::max<std::size_t>(1, m.choices.size());
    const std::size_t A = job.actor_count(), n = job.top_level_count();
    std::ostringstream o;
    o << "/* hrcplan export --format promela: job \"" << job.name() << "\", failure bound K = "
      << options.max_failures << (options.actor_loss ? ", optional actors may be lost" : "") << ".\n"
      << "   Generated; the scheduler of SEMANTICS.md section 4 over the tables below.\n"
      << "   Nodes:";
    for (std::size_t x = 0; x < N; ++x)
        o << (x % 6 == 0 ? "\n    " : " ") << x << "=" << m.nodes[x].name;
    o << "\n   Scenarios:";
    for (std::size_t i = 0; i < space.size(); ++i)
        o << "\n    " << i << "=" << describe(job, space[i]);
    o << " */\n\n";
    o << "#define N " << N << "\n#define F " << F << "\n#define C " << C << "\n#define A " << A
      << "\n#define NTOP " << n << "\n#define K " << options.max_failures << "\n#define FINAL "
      << job.final_task() << "\n#define LOSS " << (options.actor_loss ? 1 : 0) << "\n#define NSC " << space.size()
      << "\n";
    // the real choice points (C is at least 1: Promela has no empty arrays)
    o << "#define NCH " << m.choices.size() << "\n";
    // the goals (SEMANTICS.md 5): the final task, or the exits of its correction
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
        o << "#define GOAL_ACH ((!corr[FINAL] && ach[FINAL]) || (corr[FINAL]" << all_of_exits("ach[", "]") << "))\n"
          << "#define GOAL_DONE (st[FINAL] == 2 || (corr[FINAL]" << all_of_exits("st[", "] == 2") << "))\n";
    }
    // (before the status names are defined: 0 pending, 1 running)
    o << "inline goals_needed() {\n  need[FINAL] = (st[FINAL] == 0); use[FINAL] = (st[FINAL] == 1)";
    for (int e : final_exits)
        o << ";\n  if :: corr[FINAL] -> need[" << e << "] = (st[" << e << "] == 0); use[" << e << "] = (st[" << e
          << "] == 1) :: else -> skip fi";
    o << "\n}\n";
    o << "#define BUDGET ((failures - lostf";
    for (ActorId a = 0; a < A; ++a)
        if (job.actor(a).optional)
            o << " + (start_present[" << a << "] && !present[" << a << "])";
    o << ") < K)\n\n";
    o << R"PML(#define PENDING 0
#define RUNNING 1
#define DONE 2
#define FAILED 3
#define NONE 255

/* ---- the state (what SPIN stores) */
byte st[N];        /* status */
byte act[N];       /* actor + 1 while running, else 0 */
byte fails[N];     /* restorable failures counted against retries */
byte rest[N];      /* restore paths inserted */
bit  corr[N];      /* correct path inserted */
byte dec[C];       /* 0 undecided, else alternative + 1 */
bit  present[A];
byte level[A];
byte failures;     /* failures so far (the core's counter) */
byte lostf;        /* of them, tasks whose actor was lost (a loss is one event of the budget) */
bit  fin;          /* the final task is done */
bit  ended;        /* nothing runs any more */
bit  i2bad;        /* a covered failure made the final task unachievable */
bit  nrok[N];      /* derived: running and may fail non-restorably (a correct path, or the job can do without it) */

/* ---- the tables (constant) */
hidden byte fk[F]; hidden byte fref[F]; hidden short fend[F]; hidden byte fch[F]; hidden byte fmode[F]; hidden byte fcond[F];
hidden short froot[N]; hidden byte condk[N]; hidden byte serves[N]; hidden byte copyk[N];
hidden byte who_kind[N]; hidden byte who_actor[N]; hidden byte tlevel[N]; hidden byte retries[N];
hidden int  tres[N]; hidden byte has_restore[N]; hidden byte has_correct[N]; hidden byte human_task[N];
hidden byte topo[N]; hidden byte scan[N];
hidden byte chowner[C]; hidden short chat[C]; hidden byte chcorr[C];
hidden byte  a_human[A]; hidden byte a_optional[A];
byte start_present[A]; /* the scenario's actors: part of the state, so that scenarios never merge */

/* ---- derived, recomputed in every step (not stored) */
hidden byte  on_[N]; hidden byte ach[N]; hidden byte need[N]; hidden byte use[N]; hidden byte fon[F];
hidden byte  vd[F]; hidden byte va[F]; hidden byte live[F];
hidden byte lab[N]; hidden byte excl[C * N]; hidden byte entry[C * N]; hidden byte alive[C];
hidden int  held;   /* resources held */
hidden byte busy[A]; /* node + 1 */
hidden int qi, qj, qx, qy, qc, qa, qt, qr, cnt, pick, pickact, altn, alt, ok, changed, round, lost;
hidden byte waive, found, any;
hidden int qc2, qx2, qb, ok2, ok3;

inline who_ok(node, actor) {
  ok = (who_kind[node] == 0 && who_actor[node] == actor) || (who_kind[node] == 1 && a_human[actor]) ||
       (who_kind[node] == 2 && !a_human[actor]);
  ok = ok && present[actor] && (!a_human[actor] || level[actor] >= tlevel[node])
}

/* active nodes and formula nodes */
inline activate() {
  for (qx : 0 .. N-1) {
    on_[qx] = (condk[qx] == 0) || (condk[qx] == 1 && rest[serves[qx]] >= copyk[qx]) || (condk[qx] == 2 && corr[serves[qx]])
  }
  for (qi : 0 .. F-1) { fon[qi] = 0 }
  for (qx : 0 .. N-1) {
    if :: on_[qx] ->
      fon[froot[qx]] = 1;
      qi = froot[qx];
      do
      :: qi < fend[froot[qx]] ->
         if
         :: fon[qi] && fmode[qi] == 1 && !on_[fcond[qi]] -> fon[qi] = 0   /* an inactive gate reads true */
         :: else -> skip
         fi;
         if
         :: fon[qi] && (fk[qi] == 2 || fk[qi] == 3) ->
            qj = qi + 1; cnt = 0;
            do
            :: qj < fend[qi] ->
               fon[qj] = (fmode[qi] != 2 || corr[fcond[qi]] || cnt == 0);
               cnt++; qj = fend[qj]
            :: else -> break
            od
         :: else -> skip
         fi;
         qi++
      :: else -> break
      od
    :: else -> skip
    fi
  }
  for (qc : 0 .. C-1) {
    alive[qc] = (qc < NCH) && fon[chat[qc]] && (fmode[chat[qc]] != 2 || corr[fcond[chat[qc]]])
  }
}

/* bottom-up values of the subtree at `root` over done (vd) and achievable (va) */
inline evaluate(root) {
  qi = fend[root] - 1;
  do
  :: qi >= root ->
     if
     :: fk[qi] == 0 -> vd[qi] = 1; va[qi] = 1
     :: fk[qi] == 1 ->
        if
        :: fmode[qi] == 1 && !on_[fcond[qi]] -> vd[qi] = 1; va[qi] = 1
        :: else -> vd[qi] = (st[fref[qi]] == DONE); va[qi] = ach[fref[qi]]
        fi
     :: fk[qi] == 2 || fk[qi] == 3 ->
        vd[qi] = (fk[qi] == 2); va[qi] = (fk[qi] == 2);
        qj = qi + 1; cnt = 0;
        do
        :: qj < fend[qi] ->
           if
           :: fmode[qi] == 2 && !corr[fcond[qi]] && cnt > 0 -> skip
           :: else ->
              if
              :: fk[qi] == 2 -> vd[qi] = vd[qi] && vd[qj]; va[qi] = va[qi] && va[qj]
              :: else -> vd[qi] = vd[qi] || vd[qj]; va[qi] = va[qi] || va[qj]
              fi
           fi;
           cnt++; qj = fend[qj]
        :: else -> break
        od
     fi;
     qi--
  :: else -> break
  od
}

inline admissible(node) {
  found = 0;
  for (qa : 0 .. A-1) { who_ok(node, qa); found = found || ok }
}

/* SEMANTICS.md 6: achievable, in topological order */
inline achievable() {
  for (qt : 0 .. N-1) {
    qx = topo[qt];
    if
    :: !on_[qx] -> ach[qx] = 0
    :: st[qx] == DONE -> ach[qx] = 1
    :: st[qx] == FAILED -> ach[qx] = 0
    :: else -> admissible(qx); evaluate(froot[qx]); ach[qx] = found && va[froot[qx]]
    fi
  }
}

/* every formula's values (after achievable) */
inline values() {
  for (qx : 0 .. N-1) { if :: on_[qx] -> evaluate(froot[qx]) :: else -> skip fi }
}

/* SEMANTICS.md 4: Needed, dependents first; an undecided choice makes needed its
   achievable alternatives only (every one when none is) */
inline needed() {
  for (qx : 0 .. N-1) { need[qx] = 0; use[qx] = 0 }
  for (qi : 0 .. F-1) { live[qi] = 0 }
  goals_needed();
  qt = N - 1;
  do
  :: qt >= 0 ->
     qx = topo[qt];
     if
     :: need[qx] ->
        live[froot[qx]] = 1;
        for (qi : froot[qx] .. fend[froot[qx]] - 1) {
          if
          :: live[qi] && fon[qi] && fk[qi] == 1 && !(fmode[qi] == 1 && !on_[fcond[qi]]) ->
             if :: st[fref[qi]] == PENDING -> need[fref[qi]] = 1
                :: st[fref[qi]] == RUNNING -> use[fref[qi]] = 1   /* a running task still of use */
                :: else -> skip fi
          :: live[qi] && fon[qi] && fk[qi] == 2 ->
             qj = qi + 1; do :: qj < fend[qi] -> live[qj] = 1; qj = fend[qj] :: else -> break od
          :: live[qi] && fon[qi] && fk[qi] == 3 ->
             if
             :: fmode[qi] == 2 && !corr[fcond[qi]] -> live[qi + 1] = 1
             :: else ->
                qc = fch[qi]; any = 0;
                qj = qi + 1; do :: qj < fend[qi] -> any = any || va[qj]; qj = fend[qj] :: else -> break od;
                qj = qi + 1; cnt = 0;
                do
                :: qj < fend[qi] ->
                   live[qj] = (dec[qc] == cnt + 1) || (dec[qc] == 0 && (!any || va[qj]));
                   cnt++; qj = fend[qj]
                :: else -> break
                od
             fi
          :: else -> skip
          fi
        }
     :: else -> skip
     fi;
     qt--
  :: else -> break
  od
}

/* SEMANTICS.md 3: exclusive sets E(o,qi) and their entries */
inline exclusive() {
  for (qc : 0 .. C-1) {
    for (qx : 0 .. N-1) { lab[qx] = 0; excl[qc * N + qx] = 0; entry[qc * N + qx] = 0 }
    if
    :: alive[qc] ->
       qj = chat[qc] + 1; cnt = 0;
       do
       :: qj < fend[chat[qc]] ->
          if
          :: fmode[chat[qc]] == 2 || fon[qj] ->
             for (qi : qj .. fend[qj] - 1) {
               if
               :: fon[qi] && fk[qi] == 1 && !(fmode[qi] == 1 && !on_[fcond[qi]]) -> lab[fref[qi]] = lab[fref[qi]] | (1 << cnt)
               :: else -> skip
               fi
             }
          :: else -> skip
          fi;
          cnt++; qj = fend[qj]
       :: else -> break
       od;
       /* the cones: labels flow to prerequisites */
       qt = N - 1;
       do
       :: qt >= 0 ->
          qx = topo[qt];
          if
          :: lab[qx] != 0 && on_[qx] ->
             for (qi : froot[qx] .. fend[froot[qx]] - 1) {
               if
               :: fon[qi] && fk[qi] == 1 && !(fmode[qi] == 1 && !on_[fcond[qi]]) -> lab[fref[qi]] = lab[fref[qi]] | lab[qx]
               :: else -> skip
               fi
             }
          :: else -> skip
          fi;
          qt--
       :: else -> break
       od;
       for (qx : 0 .. N-1) {
         if
         :: lab[qx] != 0 && (lab[qx] & (lab[qx] - 1)) == 0 ->
            alt = 0; do :: (lab[qx] >> alt) != 1 -> alt++ :: else -> break od;
            excl[qc * N + qx] = alt + 1
         :: else -> skip
         fi
       }
       for (qx : 0 .. N-1) {
         if
         :: excl[qc * N + qx] != 0 ->
            entry[qc * N + qx] = 1;
            for (qi : froot[qx] .. fend[froot[qx]] - 1) {
              if
              :: fon[qi] && fk[qi] == 1 && !(fmode[qi] == 1 && !on_[fcond[qi]]) && lab[fref[qi]] == (1 << (excl[qc * N + qx] - 1)) ->
                 entry[qc * N + qx] = 0
              :: else -> skip
              fi
            }
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

inline derive() { activate(); achievable(); values(); needed(); exclusive() }

/* the level rule for node `node` on a human of level `lv`: ok = 1 when it holds */
inline level_rule(node, lv) {
  ok = 1;
  for (qc : 0 .. C-1) {
    if
    :: alive[qc] && excl[qc * N + node] != 0 ->
       for (qx : 0 .. N-1) {
         if
         :: excl[qc * N + qx] != 0 && excl[qc * N + qx] != excl[qc * N + node] && entry[qc * N + qx] &&
            human_task[qx] && need[qx] && ach[qx] && tlevel[node] < tlevel[qx] && tlevel[qx] <= lv -> ok = 0
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

/* the paper's rule for node2 on a human of level lv2 (a second copy, for team_rule): ok2 */
inline paper_rule2(node2, lv2) {
  ok2 = 1;
  for (qc2 : 0 .. C-1) {
    if
    :: alive[qc2] && excl[qc2 * N + node2] != 0 ->
       for (qx2 : 0 .. N-1) {
         if
         :: excl[qc2 * N + qx2] != 0 && excl[qc2 * N + qx2] != excl[qc2 * N + node2] && entry[qc2 * N + qx2] &&
            human_task[qx2] && need[qx2] && ach[qx2] && tlevel[node2] < tlevel[qx2] && tlevel[qx2] <= lv2 -> ok2 = 0
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

/* the level rule across the team (SEMANTICS.md 4): ok = 0 when a ready, needed,
   achievable equivalent of a higher level could start now on another free human
   whom the paper's rule lets take it (busy and held are fresh) */
inline team_rule(node, actor) {
  for (qc : 0 .. C-1) {
    if
    :: ok && alive[qc] && excl[qc * N + node] != 0 ->
       for (qx : 0 .. N-1) {
         if
         :: ok && excl[qc * N + qx] != 0 && excl[qc * N + qx] != excl[qc * N + node] && entry[qc * N + qx] &&
            human_task[qx] && need[qx] && ach[qx] && tlevel[node] < tlevel[qx] && st[qx] == PENDING &&
            vd[froot[qx]] && (held & tres[qx]) == 0 ->
            for (qb : 0 .. A-1) {
              if
              :: ok && qb != actor && a_human[qb] && busy[qb] == 0 ->
                 ok3 = (who_kind[qx] == 0 && who_actor[qx] == qb) || who_kind[qx] == 1;
                 ok3 = ok3 && present[qb] && level[qb] >= tlevel[qx];
                 if :: ok3 -> paper_rule2(qx, level[qb]); if :: ok2 -> ok = 0 :: else -> skip fi :: else -> skip fi
              :: else -> skip
              fi
            }
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

/* the first startable node in scan order and its actor, or pick = NONE */
inline next_start() {
  pick = NONE;
  held = 0;
  for (qa : 0 .. A-1) { busy[qa] = 0 }
  for (qx : 0 .. N-1) {
    if :: st[qx] == RUNNING -> held = held | tres[qx]; busy[act[qx] - 1] = qx + 1 :: else -> skip fi
  }
  for (qt : 0 .. N-1) {
    qy = scan[qt];
    if
    :: pick == NONE && on_[qy] && st[qy] == PENDING && need[qy] && vd[froot[qy]] && (held & tres[qy]) == 0 ->
       for (qa : 0 .. A-1) {
         if
         :: pick == NONE && busy[qa] == 0 ->
            who_ok(qy, qa);
            if
            :: ok && a_human[qa] && !waive -> level_rule(qy, level[qa]); team_rule(qy, qa)
            :: else -> skip
            fi;
            if :: ok -> pick = qy; pickact = qa :: else -> skip fi
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

/* start pick on pickact: the properties I1, I4, I5 first */
inline start_it() {
  assert(st[pick] == PENDING && on_[pick]);           /* I4 */
  assert(vd[froot[pick]]);                               /* I4: precedence on done */
  assert(present[pickact] && busy[pickact] == 0);        /* I4: actor */
  assert((held & tres[pick]) == 0);                      /* I4: resources */
  assert(need[pick]);                                    /* I1 */
  if :: a_human[pickact] && !waive -> level_rule(pick, level[pickact]); team_rule(pick, pickact); assert(ok) /* I5 */ :: else -> skip fi;
  st[pick] = RUNNING; act[pick] = pickact + 1;
  /* the choices it is exclusive to, when they may be decided */
  for (qc : 0 .. C-1) {
    if
    :: alive[qc] && dec[qc] == 0 && excl[qc * N + pick] != 0 ->
       any = 0; qj = chat[qc] + 1; cnt = 0; found = 0;
       do
       :: qj < fend[chat[qc]] ->
          if :: fmode[chat[qc]] == 2 && !corr[fcond[chat[qc]]] && cnt > 0 -> skip
             :: else -> any = any || va[qj]; if :: cnt + 1 == excl[qc * N + pick] -> found = va[qj] :: else -> skip fi
          fi;
          cnt++; qj = fend[qj]
       :: else -> break
       od;
       if :: found || !any -> dec[qc] = excl[qc * N + pick] :: else -> skip fi
    :: else -> skip
    fi
  }
}

/* ---- one step: the environment's move (mv, mx), then schedule(); the only
   copy of the scheduler's code in the model */
byte mv, mx;          /* reset to 0 at the end of every step */
bit started;
hidden byte fnode, frest, flost, dofail, before, covered, sci;
hidden byte sc_present[NSC * A]; hidden byte sc_level[NSC * A];

/* The step as a phase machine, so that each piece of the scheduler's code
   appears once (SPIN bounds the size of a d_step):
   1 the move; 2 a completion's satisfied choices; 3 a failure; 4-5 normalize
   (choices satisfied or re-opened, in rounds); 6-7 I2; 8-9 schedule() (one
   start at a time, the level rule waived when nothing runs and nothing starts);
   10 the end of the step. `dv`: derive first, then go to phase `nx`. */
hidden byte ph, nx, dv;

inline step() {
  dofail = 0; ph = 1; dv = 0;
  do
  :: dv -> derive(); dv = 0; ph = nx
  :: !dv && ph == 0 -> break
  :: !dv && ph == 1 ->
     if
     :: mv == 9 ->
        printf("SCENARIO %d\n", mx);
        for (qa : 0 .. A-1) { present[qa] = sc_present[mx * A + qa]; start_present[qa] = present[qa]; level[qa] = sc_level[mx * A + qa] }
        started = 1; round = 0; dv = 1; nx = 5   /* start(): choices satisfied at once (`true | ...`) */
     :: mv == 1 -> printf("EVENT succeeded %d\n", mx); st[mx] = DONE; act[mx] = 0; dv = 1; nx = 2
     :: mv == 2 || mv == 3 ->
        if :: mv == 2 -> printf("EVENT restorable %d\n", mx) :: else -> printf("EVENT non_restorable %d\n", mx) fi;
        fnode = mx; frest = (mv == 2); flost = 0; dofail = 1; dv = 1; nx = 3
     :: mv == 4 ->
        printf("EVENT lost %d\n", mx);
        present[mx] = 0; qy = NONE;
        for (qx : 0 .. N-1) { if :: st[qx] == RUNNING && act[qx] == mx + 1 -> qy = qx :: else -> skip fi }
        if :: qy != NONE -> fnode = qy; frest = 1; flost = 1; dofail = 1; dv = 1; nx = 3
           :: else -> round = 0; dv = 1; nx = 5
        fi
     fi
  :: !dv && ph == 2 ->
     /* pending dependents of mx: their undecided choices satisfied on the done set */
     for (qc : 0 .. C-1) {
       if
       :: alive[qc] && dec[qc] == 0 && st[chowner[qc]] == PENDING ->
          found = 0;
          for (qi : froot[chowner[qc]] .. fend[froot[chowner[qc]]] - 1) {
            if :: fon[qi] && fk[qi] == 1 && fref[qi] == mx && !(fmode[qi] == 1 && !on_[fcond[qi]]) -> found = 1 :: else -> skip fi
          }
          if
          :: found ->
             qj = chat[qc] + 1; cnt = 0; alt = 0;
             do
             :: qj < fend[chat[qc]] ->
                if :: fmode[chat[qc]] == 2 && !corr[fcond[chat[qc]]] && cnt > 0 -> skip
                   :: else -> if :: alt == 0 && vd[qj] -> alt = cnt + 1 :: else -> skip fi
                fi;
                cnt++; qj = fend[qj]
             :: else -> break
             od;
             if :: alt != 0 -> dec[qc] = alt :: else -> skip fi
          :: else -> skip
          fi
       :: else -> skip
       fi
     }
     dv = 1; nx = 8
  :: !dv && ph == 3 ->
     /* SEMANTICS.md 5: restore and retry, correct around, or fail (flost: the actor left) */
     before = GOAL_ACH;
     covered = !flost && ((frest && has_restore[fnode]) || (!frest && has_correct[fnode]));
     act[fnode] = 0;
     failures++;
     if :: flost -> lostf++ :: else -> skip fi;
     if
     :: failures <= K && frest && (flost || fails[fnode] < retries[fnode]) ->
        if :: !flost -> fails[fnode]++ :: else -> skip fi;
        st[fnode] = PENDING;
        if :: has_restore[fnode] -> rest[fnode]++ :: else -> skip fi
     :: else ->
        st[fnode] = FAILED;
        if
        :: failures <= K && has_correct[fnode] ->
           /* the users' refs to fnode become fnode | last-correct, decided for the correction */
           for (qc : 0 .. C-1) { if :: chcorr[qc] == fnode && fon[chat[qc]] -> dec[qc] = 2 :: else -> skip fi }
           corr[fnode] = 1
        :: else -> skip
        fi
     fi;
     round = 0; dv = 1; nx = 5
  :: !dv && ph == 5 ->
     /* one round of normalize (derived data is fresh) */
     changed = 0;
     for (qc : 0 .. C-1) {
       if
       :: alive[qc] && st[chowner[qc]] == PENDING ->
          qj = chat[qc] + 1; cnt = 0; found = 0; alt = 0;
          do
          :: qj < fend[chat[qc]] ->
             if :: fmode[chat[qc]] == 2 && !corr[fcond[chat[qc]]] && cnt > 0 -> skip
                :: else ->
                   if
                   :: dec[qc] == 0 && !found && vd[qj] -> found = 1; alt = cnt + 1
                   :: dec[qc] != 0 && !found && va[qj] -> found = 1; alt = cnt + 1
                   :: else -> skip
                   fi
             fi;
             cnt++; qj = fend[qj]
          :: else -> break
          od;
          if
          :: dec[qc] == 0 && found -> dec[qc] = alt; changed = 1
          :: dec[qc] != 0 && found ->
             qj = chat[qc] + 1; cnt = 0; any = 0;
             do :: qj < fend[chat[qc]] -> if :: cnt + 1 == dec[qc] -> any = va[qj] :: else -> skip fi; cnt++; qj = fend[qj]
                :: else -> break od;
             if :: !any -> dec[qc] = 0; changed = 1 :: else -> skip fi   /* re-opened: undecided again */
          :: else -> skip
          fi
       :: else -> skip
       fi
     }
     if
     :: changed && round < C -> round++; dv = 1; nx = 5
     :: else -> if :: dofail -> ph = 6 :: else -> dv = 1; nx = 8 fi
     fi
  :: !dv && ph == 6 ->
     /* I2 applies to a failure event whose recovery path (restore for a restorable
        one, correct for the other) exists and is admissible in the scenario */
     for (qx : 0 .. N-1) {
       if
       :: covered && serves[qx] == fnode && ((frest && condk[qx] == 1 && copyk[qx] == 1) || (!frest && condk[qx] == 2)) ->
          admissible(qx); covered = covered && found
       :: else -> skip
       fi
     }
     dv = 1; nx = 7
  :: !dv && ph == 7 ->
     i2bad = before && covered && !GOAL_ACH;
     assert(!i2bad);                                   /* I2 */
     waive = 0; ph = 9
  :: !dv && ph == 8 -> waive = 0; ph = 9
  :: !dv && ph == 9 ->
     /* SEMANTICS.md 4: running tasks of no more use are abandoned (derived data is fresh) */
     for (qx : 0 .. N-1) {
       if :: st[qx] == RUNNING && !use[qx] -> printf("ABANDON %d\n", qx); st[qx] = PENDING; act[qx] = 0 :: else -> skip fi
     }
     next_start();
     if
     :: pick != NONE -> start_it(); waive = 0; dv = 1; nx = 9
     :: else ->
        cnt = 0; for (qx : 0 .. N-1) { if :: st[qx] == RUNNING -> cnt++ :: else -> skip fi };
        if :: cnt == 0 && !waive -> waive = 1 :: else -> ph = 10 fi
     fi
  :: !dv && ph == 10 ->
     fin = GOAL_DONE;
     cnt = 0; for (qx : 0 .. N-1) { if :: st[qx] == RUNNING -> cnt++ :: else -> skip fi };
     ended = (cnt == 0);
     if
     :: ended -> assert(fin || !GOAL_ACH); /* I3: no deadlock */ assert(fin) /* I7: resilience */
     :: else -> skip
     fi;
     /* which running tasks the environment may fail non-restorably (SEMANTICS.md 9):
        those with a correct path, and those the job can finish without */
     for (qy : 0 .. N-1) {
       ok = 0;
       if
       :: st[qy] == RUNNING && has_correct[qy] -> ok = 1
       :: st[qy] == RUNNING && !has_correct[qy] -> st[qy] = FAILED; achievable(); ok = GOAL_ACH; st[qy] = RUNNING
       :: else -> skip
       fi;
       nrok[qy] = ok
     }
     ph = 0
  od;
  mv = 0; mx = 0
}

)PML";
    // the tables, in d_steps of bounded size (SPIN bounds a d_step) inside one atomic,
    // whose inner states are not stored
    std::ostringstream tables;

    for (std::size_t i = 0; i < F; ++i) {
        const FNode& f = m.f[i];
        tables << "    fk[" << i << "] = " << f.kind << "; fref[" << i << "] = " << f.ref << "; fend[" << i
          << "] = " << f.end << "; fch[" << i << "] = " << f.choice << "; fmode[" << i << "] = " << f.mode
          << "; fcond[" << i << "] = " << f.cond << ";\n";
    }
    for (std::size_t x = 0; x < N; ++x) {
        const PNode& p = m.nodes[x];
        Who w = job.who(p.origin);
        std::uint32_t res = 0;
        for (ResourceId r : job.resources(p.origin))
            res |= 1u << r;
        tables << "    froot[" << x << "] = " << p.root << "; condk[" << x << "] = " << p.cond_kind << "; serves[" << x
          << "] = " << p.serves << "; copyk[" << x << "] = " << p.k << "; who_kind[" << x << "] = "
          << (w.kind == Who::Kind::actor ? 0 : w.kind == Who::Kind::any_human ? 1 : 2) << "; who_actor[" << x
          << "] = " << w.actor << "; tlevel[" << x << "] = " << (job.is_human_task(p.origin) ? job.level(p.origin) : 0)
          << "; retries[" << x << "] = " << job.retries(p.origin) << "; tres[" << x << "] = " << res
          << "; has_restore[" << x << "] = " << (p.cond_kind == 0 && job.restore_block(p.origin) != no_block)
          << "; has_correct[" << x << "] = " << (p.cond_kind == 0 && job.correct_block(p.origin) != no_block)
          << "; human_task[" << x << "] = " << job.is_human_task(p.origin) << "; topo[" << x << "] = " << m.topo[x]
          << "; scan[" << x << "] = " << m.scan[x] << ";\n";
    }
    for (std::size_t c = 0; c < m.choices.size(); ++c)
        tables << "    chowner[" << c << "] = " << m.choices[c].owner << "; chat[" << c << "] = " << m.choices[c].at
          << "; chcorr[" << c << "] = " << (m.choices[c].corr_of < 0 ? 255 : m.choices[c].corr_of) << ";\n";
    if (m.choices.empty())
        tables << "    chowner[0] = 0; chat[0] = 0; chcorr[0] = 255;\n";
    for (ActorId a = 0; a < A; ++a)
        tables << "    a_human[" << a << "] = " << (job.actor(a).kind == ActorKind::human) << "; a_optional[" << a
          << "] = " << job.actor(a).optional << ";\n";
    for (std::size_t i = 0; i < space.size(); ++i)
        for (ActorId a = 0; a < A; ++a)
            tables << "    sc_present[" << i * A + a << "] = " << space[i].present[a] << "; sc_level[" << i * A + a
              << "] = " << space[i].level[a] << ";\n";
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
        o << "       :: started && st[" << X << "] == RUNNING && nrok[" << X << "] && BUDGET -> mv = 3; mx = " << X
          << "\n";
    }
    if (options.actor_loss)
        for (ActorId a = 0; a < A; ++a)
            if (job.actor(a).optional)
                o << "       :: started && !ended && present[" << a << "] && BUDGET -> mv = 4; mx = " << a << "\n";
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

DotOptions::Direction dot_direction(const Job& job) {
    // ranks of the top-level tasks by the longest precedence chain (Kahn's order,
    // iterative; tasks on a cycle, which check reports, keep rank 0)
    const std::size_t n = job.top_level_count();
    std::vector<std::vector<TaskId>> next(n);
    std::vector<std::size_t> pending(n, 0), rank(n, 0);
    for (TaskId t = 0; t < n; ++t)
        for_each_ref(job.precedence(t), [&](TaskId r) {
            if (r < n) {
                next[r].push_back(t);
                ++pending[t];
            }
        });
    std::vector<TaskId> ready;
    for (TaskId t = 0; t < n; ++t)
        if (pending[t] == 0)
            ready.push_back(t);
    while (!ready.empty()) {
        TaskId t = ready.back();
        ready.pop_back();
        for (TaskId s : next[t]) {
            rank[s] = std::max(rank[s], rank[t] + 1);
            if (--pending[s] == 0)
                ready.push_back(s);
        }
    }
    std::map<std::size_t, std::size_t> width;
    std::size_t depth = 0, breadth = 0;
    for (TaskId t = 0; t < n; ++t) {
        depth = std::max(depth, rank[t] + 1);
        breadth = std::max(breadth, ++width[rank[t]]);
    }
    return depth <= 8 || depth <= breadth ? DotOptions::Direction::left_right : DotOptions::Direction::top_bottom;
}

namespace {
// `&` as `&amp;`: Graphviz decodes character references in labels and tooltips
std::string amp(std::string_view text) {
    std::string e;
    for (char c : text)
        e += c == '&' ? std::string("&amp;") : std::string(1, c);
    return e;
}
} // namespace

std::string export_dot(const Job& job, const DotOptions& options) {
    std::ostringstream o;
    auto q = [](std::string_view s) { return quote(s); };
    const bool traced = !options.marks.empty();
    auto direction = options.direction == DotOptions::Direction::automatic ? dot_direction(job) : options.direction;
    o << "digraph " << q(job.name()) << " {\n  rankdir="
      << (direction == DotOptions::Direction::top_bottom ? "TB" : "LR") << ";\n  node [fontname=\"Helvetica\", fontsize=11];\n"
      << "  edge [color=\"#555555\", fontname=\"Helvetica\", fontsize=10];\n  label=" << q(amp(std::string(job.name()) + (traced ? " (coloured by the run)" : "")))
      << "; labelloc=t; fontname=\"Helvetica\";\n";
    int gate = 0;
    std::function<std::string(FormulaView, const std::string&)> node = [&](FormulaView f, const std::string& owner) {
        switch (f.kind()) {
        case FormulaView::Kind::truth: return std::string();
        case FormulaView::Kind::ref: return q(job.qualified_id(f.task()));
        case FormulaView::Kind::all:
        case FormulaView::Kind::any: {
            bool any = f.kind() == FormulaView::Kind::any;
            std::string id = "\"" + std::string(any ? "or" : "and") + std::to_string(gate++) + "\"";
            o << "  " << id << " [label=\"" << (any ? "|" : "&") << "\", shape=" << (any ? "diamond" : "circle")
              << (any ? ", style=filled, fillcolor=\"#ffe9a8\", tooltip=\"choice point of " + owner + "\""
                      : ", tooltip=\"all of these before " + owner + "\"")
              << ", width=0.3, height=0.3, fixedsize=true];\n";
            for (FormulaView op : f) {
                std::string from = node(op, owner);
                if (!from.empty())
                    o << "  " << from << " -> " << id << ";\n";
            }
            return id;
        }
        }
        return std::string();
    };
    auto actor_fill = [&](TaskId t) { return job.is_human_task(t) ? "#dbe9ff" : "#ffe3c2"; };
    auto task = [&](TaskId t) {
        const std::string id = job.qualified_id(t);
        // the id, the description (cut to 32 characters), the actor, level,
        // duration and resources: what a reviewer reads off the box
        auto esc = [](std::string_view text) {
            std::string e;
            for (char c : text) {
                if (c == '"' || c == '\\')
                    e += '\\';
                if (c == '&')
                    e += "&amp;"; // Graphviz decodes entities in labels: `&amp;` in a description stays
                else
                    e += (c == '\n' || c == '\r' || c == '\t') ? ' ' : c;
            }
            return e;
        };
        std::string label = id;
        std::string_view d = job.description(t);
        if (!d.empty()) {
            // the first 32 characters (UTF-8 code points, not bytes)
            std::size_t cut = 0, chars = 0;
            while (cut < d.size() && chars < 32) {
                ++cut;
                while (cut < d.size() && (static_cast<unsigned char>(d[cut]) & 0xC0) == 0x80)
                    ++cut; // the rest of this character's sequence
                ++chars;
            }
            std::string shown(d.substr(0, cut));
            label += "\\n" + esc(shown) + (d.size() > shown.size() ? "..." : "");
        }
        label += "\\n" + job.who_text(t);
        if (job.is_human_task(t) && job.level(t) > 1)
            label += ", level " + std::to_string(job.level(t));
        {
            std::ostringstream dur;
            dur << job.duration(t);
            label += ", duration " + dur.str();
            if (job.retries(t) > 0)
                label += ", retries " + std::to_string(job.retries(t));
        }
        if (!job.resources(t).empty()) {
            label += "\\nuses";
            for (std::size_t k = 0; k < job.resources(t).size(); ++k)
                label += (k ? ", " : " ") + esc(job.resource_name(job.resources(t)[k]));
        }
        std::string style = "rounded,filled", fill = actor_fill(t), color = "#333333", font = "#000000";
        std::string tooltip = job.description(t).empty() ? id : std::string(job.description(t));
        int pen = 1;
        if (traced) {
            auto m = options.marks.find(id);
            TaskMark mark = m == options.marks.end() ? TaskMark{} : m->second;
            using O = TaskMark::Outcome;
            switch (mark.outcome) {
            case O::untouched: fill = "#ffffff"; break;
            case O::running: fill = "#fff3b0"; tooltip += " (running at the end)"; break;
            case O::done: fill = "#b7e4c7"; tooltip += " (done)"; break;
            case O::failed: fill = "#f4a3a3"; tooltip += " (failed)"; break;
            case O::discarded:
                fill = "#e0e0e0";
                style += ",dashed";
                font = "#777777";
                tooltip += " (discarded)";
                break;
            case O::abandoned:
                fill = "#f5b041";
                style += ",dashed";
                tooltip += " (abandoned while it ran: its choice went another way)";
                break;
            }
            if (mark.failed_once && mark.outcome != O::failed) {
                color = "#c0392b";
                pen = 3;
                tooltip += ", after a failure";
            }
            if (mark.recovery) {
                color = mark.failed_once ? color : "#1f5fbf";
                pen = std::max(pen, 2);
                tooltip += ", brought in by a failure";
            }
        }
        if (t == job.final_task())
            style += ",bold", pen = std::max(pen, 2);
        o << "  " << q(id) << " [shape=box, style=\"" << style << "\", fillcolor=\"" << fill << "\", color=\""
          << color << "\", fontcolor=\"" << font << "\", penwidth=" << pen << ", label=\"" << label
          << "\", tooltip=" << q(amp(tooltip)) << "];\n";
        std::string from = node(job.precedence(t), id);
        if (!from.empty())
            o << "  " << from << " -> " << q(id) << ";\n";
    };
    for (TaskId t = 0; t < job.top_level_count(); ++t)
        task(t);
    for (BlockId b = 0; b < job.block_count(); ++b) {
        const Block& blk = job.block(b);
        o << "  subgraph \"cluster_" << b << "\" {\n    label="
          << q(std::string(to_string(blk.kind)) + " path of " + job.qualified_id(blk.owner))
          << "; style=dashed; color=\"#888888\"; fontsize=10;\n";
        for (TaskId x = blk.first; x < blk.first + blk.count; ++x)
            task(x);
        o << "  }\n  " << q(job.qualified_id(blk.first + blk.count - 1)) << " -> " << q(job.qualified_id(blk.owner))
          << " [style=dashed, color=\"#888888\", label=" << q(std::string(to_string(blk.kind))) << "];\n";
    }
    if (options.legend) {
        o << "  subgraph cluster_legend {\n    label=\"legend\"; style=solid; color=\"#bbbbbb\"; fontsize=10;\n"
          << "    node [shape=box, style=\"rounded,filled\", fontsize=9, width=0.9, height=0.3];\n";
        std::vector<std::pair<std::string, std::string>> keys;
        if (traced)
            keys = {{"done", "fillcolor=\"#b7e4c7\""},
                    {"failed", "fillcolor=\"#f4a3a3\""},
                    {"done after a failure", "fillcolor=\"#b7e4c7\", color=\"#c0392b\", penwidth=3"},
                    {"recovery", "fillcolor=\"#b7e4c7\", color=\"#1f5fbf\", penwidth=2"},
                    {"discarded", "fillcolor=\"#e0e0e0\", style=\"rounded,filled,dashed\", fontcolor=\"#777777\""},
                    {"abandoned while running", "fillcolor=\"#f5b041\", style=\"rounded,filled,dashed\""},
                    {"running", "fillcolor=\"#fff3b0\""},
                    {"not reached", "fillcolor=\"#ffffff\""}};
        else
            keys = {{"human task", "fillcolor=\"#dbe9ff\""}, {"robot task", "fillcolor=\"#ffe3c2\""}};
        keys.push_back({"choice point (|)", "shape=diamond, fillcolor=\"#ffe9a8\", style=filled"});
        keys.push_back({"all of (&)", "shape=circle, style=solid, width=0.3, fixedsize=false"});
        keys.push_back({"final task", "fillcolor=\"#ffffff\", style=\"rounded,filled,bold\", penwidth=2"});
        keys.push_back({"recovery block", "fillcolor=\"#ffffff\", style=\"rounded,filled,dashed\", color=\"#888888\""});
        for (const auto& k : options.extra_legend)
            keys.push_back(k);
        for (std::size_t i = 0; i < keys.size(); ++i)
            o << "    \"legend" << i << "\" [label=" << q(keys[i].first) << ", " << keys[i].second << "];\n";
        for (std::size_t i = 1; i < keys.size(); ++i)
            o << "    \"legend" << i - 1 << "\" -> \"legend" << i << "\" [style=invis];\n";
        o << "  }\n";
    }
    o << "}\n";
    return o.str();
}

} // namespace hrcplan::verify
