// The adapted graph: choice points, exclusive sets and equivalent tasks
// (docs/semantics.md#3-choice-points-cones-exclusive-sets-equivalent-tasks), and the graph
// surgery of recovery (docs/semantics.md#9-recovery).
#include <hrcplan/detail/graph.hpp>
#include <hrcplan/detail/job_data.hpp>

#include <algorithm>
#include <bit>
#include <mutex>
#include <queue>
#include <tuple>
#include <unordered_map>

namespace hrcplan::detail {

namespace {

constexpr std::uint32_t no_choice = 0xFFFFFFFFu;

void assign_choice_ids(Graph& g, std::uint32_t root) {
    FormulaView f(&g.formulas[root]);
    for (std::uint32_t i = 0; i < f.size(); ++i) {
        std::uint32_t at = root + i;
        if (g.formulas[at].kind() == FormulaNode::Kind::any && g.choice_at[at] == no_choice) {
            g.choice_at[at] = static_cast<std::uint32_t>(g.choices.size());
            g.choices.emplace_back();
        }
    }
}

// E(o,i) for one choice point: a backward walk from the alternatives' tasks in
// decreasing topological rank, labelling each task with the alternatives whose
// cone holds it. It stops as soon as only shared tasks are left to visit: the
// ancestors of a shared task are shared too, so the cost is the size of the
// exclusive regions plus their frontier, not of the cones.
// Per-node scratch for exclusive_sets, reused across choice points: only the
// entries a walk touched are reset.
struct Scratch {
    std::vector<std::uint64_t> label;
    std::vector<char> queued;
    std::vector<NodeId> touched;
    explicit Scratch(std::size_t n) : label(n, 0), queued(n, 0) {}
    void reset() {
        for (NodeId x : touched) {
            label[x] = 0;
            queued[x] = 0;
        }
        touched.clear();
    }
};

void exclusive_sets(const Graph& g, ChoicePoint& c, const std::vector<std::uint32_t>& rank,
                    Scratch& scratch) {
    const std::size_t k = c.alternatives.size();
    c.exclusive.assign(k, {});
    c.entries.assign(k, {});
    if (k > 64) // wider choices than a label holds: treat every task as shared
        return;
    auto& label = scratch.label;
    auto& queued = scratch.queued;
    std::priority_queue<std::pair<std::uint32_t, NodeId>> queue;
    std::size_t single_in_queue = 0;
    auto single = [](std::uint64_t l) { return std::popcount(l) == 1; };
    auto reach = [&](NodeId w, std::uint64_t bits) {
        std::uint64_t& l = label[w];
        std::uint64_t old = l;
        l |= bits;
        char& q = queued[w];
        if (!q) {
            q = 1;
            scratch.touched.push_back(w);
            queue.emplace(rank[w], w);
            if (single(l))
                ++single_in_queue;
        } else if (single(old) && !single(l)) {
            --single_in_queue;
        }
    };
    for (std::size_t i = 0; i < k; ++i)
        for_each_ref(FormulaView(&g.formulas[c.alternatives[i]]),
                     [&](TaskId u) { reach(u, std::uint64_t{1} << i); });
    while (!queue.empty() && single_in_queue > 0) {
        NodeId u = queue.top().second;
        queue.pop();
        std::uint64_t l = label[u]; // stays marked queued: a task is visited once
        if (single(l)) {
            --single_in_queue;
            c.exclusive[static_cast<std::size_t>(std::countr_zero(l))].push_back(u);
        }
        for_each_ref(g.formula(u), [&](TaskId w) { reach(w, l); });
    }
    for (std::size_t i = 0; i < k; ++i) {
        std::uint64_t bit = std::uint64_t{1} << i;
        std::sort(c.exclusive[i].begin(), c.exclusive[i].end());
        for (NodeId x : c.exclusive[i]) {
            bool entry = true;
            for_each_ref(g.formula(x), [&](TaskId w) {
                if (label[w] == bit)
                    entry = false;
            });
            if (entry)
                c.entries[i].push_back(x);
        }
    }
    scratch.reset();
}

void emit_order(const Graph& g, NodeId n, const std::vector<std::vector<NodeId>>& copies,
                std::vector<NodeId>& out) {
    for (NodeId c : copies[n])
        emit_order(g, c, copies, out);
    out.push_back(n);
}

} // namespace

Graph initial_graph(const Job& job) {
    Graph g;
    const auto& d = data_of(job);
    g.formulas = d.formulas;
    g.choice_at.assign(g.formulas.size(), no_choice);
    g.nodes.resize(job.top_level_count());
    for (TaskId t = 0; t < job.top_level_count(); ++t) {
        g.nodes[t].origin = t;
        g.nodes[t].name = std::string(job.id(t));
        g.nodes[t].formula = d.tasks[t].formula;
        assign_choice_ids(g, g.nodes[t].formula);
    }
    g.final = job.final_task();
    g.goals = {g.final};
    analyse(job, g);
    return g;
}

void analyse(const Job& job, Graph& g) {
    const std::size_t n = g.nodes.size();
    // scan order: recovery copies just before the task they serve
    std::vector<std::vector<NodeId>> copies(n);
    for (NodeId x = 0; x < n; ++x)
        if (g.nodes[x].serves != no_node)
            copies[g.nodes[x].serves].push_back(x);
    g.order.clear();
    g.order.reserve(n);
    for (NodeId x = 0; x < n; ++x)
        if (g.nodes[x].serves == no_node)
            emit_order(g, x, copies, g.order);
    // dependents (CSR) and a topological order (Kahn, smallest id first)
    std::vector<std::uint32_t> indegree(n, 0), count(n + 1, 0);
    std::vector<NodeId> last(n, no_node);
    std::vector<std::pair<NodeId, NodeId>> edges; // (dependency, dependent)
    for (NodeId x = 0; x < n; ++x)
        for_each_ref(g.formula(x), [&](TaskId u) {
            if (last[u] == x)
                return;
            last[u] = x;
            edges.emplace_back(u, x);
        });
    for (auto [u, x] : edges) {
        ++count[u + 1];
        ++indegree[x];
    }
    for (std::size_t i = 1; i <= n; ++i)
        count[i] += count[i - 1];
    g.dependents_off = count;
    g.dependents.assign(edges.size(), 0);
    std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
    for (auto [u, x] : edges) // edges are in increasing dependent order
        g.dependents[fill[u]++] = x;
    g.topo.clear();
    g.topo.reserve(n);
    std::vector<NodeId> ready;
    for (NodeId x = 0; x < n; ++x)
        if (indegree[x] == 0)
            ready.push_back(x);
    for (std::size_t i = 0; i < ready.size(); ++i) {
        NodeId u = ready[i];
        g.topo.push_back(u);
        for (NodeId x : g.dependents_of(u))
            if (--indegree[x] == 0)
                ready.push_back(x);
    }
    std::vector<std::uint32_t>& rank = g.rank;
    rank.assign(n, 0);
    for (std::size_t i = 0; i < g.topo.size(); ++i)
        rank[g.topo[i]] = static_cast<std::uint32_t>(i);
    g.position.assign(n, 0);
    for (std::size_t i = 0; i < g.order.size(); ++i)
        g.position[g.order[i]] = static_cast<std::uint32_t>(i);
    // choice points: owners and alternatives from the live formulas
    for (auto& c : g.choices) {
        c.owner = no_node;
        c.alternatives.clear();
    }
    for (NodeId x = 0; x < n; ++x) {
        std::uint32_t root = g.nodes[x].formula;
        FormulaView f(&g.formulas[root]);
        for (std::uint32_t i = 0; i < f.size(); ++i) {
            std::uint32_t at = root + i;
            if (g.formulas[at].kind() != FormulaNode::Kind::any)
                continue;
            ChoicePoint& c = g.choices[g.choice_at[at]];
            c.owner = x;
            c.at = at;
            for (FormulaView op : FormulaView(&g.formulas[at]))
                c.alternatives.push_back(g.offset(op));
        }
    }
    // (node, choice, alternative) and (node, equivalent) pairs, then CSR by node
    std::vector<std::tuple<NodeId, std::uint32_t, std::uint32_t>> memberships;
    std::vector<std::pair<NodeId, NodeId>> equivalent_pairs;
    Scratch scratch(n);
    for (std::uint32_t id = 0; id < g.choices.size(); ++id) {
        ChoicePoint& c = g.choices[id];
        if (c.owner == no_node) {
            c.exclusive.clear();
            c.entries.clear();
            continue;
        }
        exclusive_sets(g, c, rank, scratch);
        for (std::uint32_t i = 0; i < c.exclusive.size(); ++i)
            for (NodeId x : c.exclusive[i]) {
                memberships.emplace_back(x, id, i);
                for (std::uint32_t j = 0; j < c.entries.size(); ++j)
                    if (j != i)
                        for (NodeId e : c.entries[j])
                            equivalent_pairs.emplace_back(x, e);
            }
    }
    std::stable_sort(memberships.begin(), memberships.end(),
                     [](const auto& a, const auto& b) { return std::get<0>(a) < std::get<0>(b); });
    std::sort(equivalent_pairs.begin(), equivalent_pairs.end());
    equivalent_pairs.erase(std::unique(equivalent_pairs.begin(), equivalent_pairs.end()),
                           equivalent_pairs.end());
    g.exclusive_off.assign(n + 1, 0);
    g.equivalents_off.assign(n + 1, 0);
    g.exclusive_of_nodes.clear();
    g.equivalents_of_nodes.clear();
    for (const auto& [x, id, i] : memberships) {
        ++g.exclusive_off[x + 1];
        g.exclusive_of_nodes.emplace_back(id, i);
    }
    for (const auto& [x, e] : equivalent_pairs) {
        ++g.equivalents_off[x + 1];
        g.equivalents_of_nodes.push_back(e);
    }
    for (std::size_t i = 1; i <= n; ++i) {
        g.exclusive_off[i] += g.exclusive_off[i - 1];
        g.equivalents_off[i] += g.equivalents_off[i - 1];
    }
    g.by_name.clear(); // recovery copies only: the job finds its own tasks
    for (NodeId x = static_cast<NodeId>(job.top_level_count()); x < n; ++x)
        g.by_name.emplace(g.nodes[x].name, x);
}

std::vector<NodeId> block_exit_copies(const Job& job, BlockId b, const std::vector<NodeId>& ids) {
    std::vector<NodeId> out;
    for (TaskId x : job.block_exits(b))
        out.push_back(ids.at(x - job.block(b).first));
    return out;
}

std::uint32_t copy_formula(Graph& g, std::uint32_t root) {
    auto at = static_cast<std::uint32_t>(g.formulas.size());
    std::uint32_t size = FormulaView(&g.formulas[root]).size();
    for (std::uint32_t i = 0; i < size; ++i) {
        g.formulas.push_back(g.formulas[root + i]);
        g.choice_at.push_back(no_choice);
    }
    assign_choice_ids(g, at);
    return at;
}

std::vector<NodeId> insert_block(const Job& job, Graph& g, BlockId b, NodeId served, int k,
                                 std::uint32_t first_formula) {
    const Block& blk = job.block(b);
    std::vector<NodeId> ids;
    std::unordered_map<TaskId, NodeId> map;
    std::string prefix =
        g.nodes[served].name + "." + std::string(to_string(blk.kind)) + std::to_string(k) + ".";
    for (TaskId x = blk.first; x < blk.first + blk.count; ++x) {
        auto id = static_cast<NodeId>(g.nodes.size());
        map[x] = id;
        GraphNode node;
        node.origin = x;
        node.name = prefix + std::string(job.id(x));
        node.serves = served;
        node.kind = blk.kind;
        g.nodes.push_back(std::move(node));
        ids.push_back(id);
    }
    for (TaskId x = blk.first; x < blk.first + blk.count; ++x) {
        FormulaView f = job.precedence(x);
        std::uint32_t root;
        if (f.kind() == FormulaView::Kind::truth) {
            root = first_formula == 0 ? 0 : copy_formula(g, first_formula);
        } else {
            root = static_cast<std::uint32_t>(g.formulas.size());
            for (std::uint32_t i = 0; i < f.size(); ++i) {
                FormulaNode node = f.data()[i];
                if (node.kind() == FormulaNode::Kind::ref)
                    node = FormulaNode::make(FormulaNode::Kind::ref, map.at(node.value()));
                g.formulas.push_back(node);
                g.choice_at.push_back(no_choice);
            }
            assign_choice_ids(g, root);
        }
        g.nodes[map[x]].formula = root;
    }
    return ids;
}

// ------------------------------------------------ graph surgery for recovery

namespace {

void push_node(Graph& g, FormulaNode node, std::uint32_t choice = 0xFFFFFFFFu) {
    g.formulas.push_back(node);
    g.choice_at.push_back(choice);
}

// The conjunction of the exits (a ref when there is one), appended to g.formulas.
void push_exits(Graph& g, const std::vector<NodeId>& exits) {
    if (exits.size() > 1)
        push_node(g, FormulaNode::make(FormulaNode::Kind::all,
                                       static_cast<std::uint32_t>(exits.size()) + 1));
    for (NodeId e : exits)
        push_node(g, FormulaNode::make(FormulaNode::Kind::ref, e));
}

} // namespace

// φ & exit1 & ... & exitk, as a new formula (existing choice points keep their ids).
std::uint32_t and_with(Graph& g, std::uint32_t root, const std::vector<NodeId>& exits) {
    FormulaNode top = g.formulas[root];
    auto at = static_cast<std::uint32_t>(g.formulas.size());
    if (top.kind() == FormulaNode::Kind::truth) {
        push_exits(g, exits);
        return at;
    }
    std::uint32_t size = FormulaView(&g.formulas[root]).size();
    bool flatten = top.kind() == FormulaNode::Kind::all;
    auto k = static_cast<std::uint32_t>(exits.size());
    push_node(g, FormulaNode::make(FormulaNode::Kind::all, flatten ? size + k : size + 1 + k));
    for (std::uint32_t i = flatten ? 1 : 0; i < size; ++i)
        push_node(g, g.formulas[root + i], g.choice_at[root + i]);
    for (NodeId e : exits)
        push_node(g, FormulaNode::make(FormulaNode::Kind::ref, e));
    return at;
}

// A copy of the formula at `old` with every ref to t replaced by
// (t | exit1 & ... & exitk), each a new choice point whose id is appended to `made`.
std::uint32_t replace_ref(Graph& g, std::uint32_t old, NodeId t, const std::vector<NodeId>& exits,
                          std::vector<std::uint32_t>& made) {
    FormulaNode node = g.formulas[old];
    auto at = static_cast<std::uint32_t>(g.formulas.size());
    switch (node.kind()) {
    case FormulaNode::Kind::truth:
        g.formulas.push_back(node);
        g.choice_at.push_back(0xFFFFFFFFu);
        return at;
    case FormulaNode::Kind::ref:
        if (node.value() != t) {
            g.formulas.push_back(node);
            g.choice_at.push_back(0xFFFFFFFFu);
            return at;
        }
        push_node(
            g,
            FormulaNode::make(FormulaNode::Kind::any, 2 + static_cast<std::uint32_t>(exits.size()) +
                                                          (exits.size() > 1 ? 1 : 0)),
            static_cast<std::uint32_t>(g.choices.size()));
        made.push_back(static_cast<std::uint32_t>(g.choices.size()));
        g.choices.emplace_back();
        g.choices.back().corrects = t;
        push_node(g, FormulaNode::make(FormulaNode::Kind::ref, t));
        push_exits(g, exits);
        return at;
    case FormulaNode::Kind::all:
    case FormulaNode::Kind::any: {
        std::vector<std::uint32_t> children;
        for (FormulaView op : FormulaView(&g.formulas[old]))
            children.push_back(g.offset(op));
        g.formulas.push_back(node);
        g.choice_at.push_back(g.choice_at[old]);
        for (std::uint32_t c : children)
            replace_ref(g, c, t, exits, made);
        auto size = static_cast<std::uint32_t>(g.formulas.size() - at);
        g.formulas[at] = FormulaNode::make(node.kind(), size);
        return at;
    }
    }
    return at;
}

namespace {

std::uint64_t graph_hash(const Graph& g) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    auto mix = [&](std::uint64_t v) { h = (h ^ v) * 0x100000001b3ull; };
    mix(g.nodes.size());
    for (const GraphNode& n : g.nodes) {
        mix(n.origin);
        mix(n.formula);
        mix(n.serves);
        for (char c : n.name)
            mix(static_cast<unsigned char>(c));
    }
    mix(g.formulas.size());
    for (FormulaNode f : g.formulas)
        mix(f.bits);
    for (NodeId goal : g.goals)
        mix(goal);
    return h;
}

// The live graphs by hash. Entries whose graph died are dropped when the pool has
// doubled since the last sweep, so it stays about as large as the live graphs.
struct GraphPool {
    std::mutex mutex;
    std::unordered_multimap<std::uint64_t, std::weak_ptr<const Graph>> graphs;
    std::size_t sweep_at = 1024;
};

GraphPool& pool() {
    static GraphPool p; // weak references only: the states own their graphs
    return p;
}

} // namespace

std::shared_ptr<const Graph> shared_graph(Graph g) {
    const std::uint64_t h = graph_hash(g);
    GraphPool& p = pool();
    std::lock_guard lock(p.mutex);
    auto [first, last] = p.graphs.equal_range(h);
    for (auto it = first; it != last; ++it)
        if (auto live = it->second.lock(); live && *live == g)
            return live;
    auto made = std::make_shared<const Graph>(std::move(g));
    if (p.graphs.size() >= p.sweep_at) {
        std::erase_if(p.graphs, [](const auto& e) { return e.second.expired(); });
        p.sweep_at = std::max<std::size_t>(1024, 2 * p.graphs.size());
    }
    p.graphs.emplace(h, made);
    return made;
}

} // namespace hrcplan::detail
