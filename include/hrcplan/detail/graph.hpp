// The adapted AND/OR graph behind a State: the job's tasks plus the recovery
// copies inserted after failures, with their (possibly rewritten) precedence, the
// choice points and their exclusive sets. Shared by every state until a recovery
// makes a new one. Not a stable API: use scheduler.hpp.
#pragma once

#include <hrcplan/job.hpp>
#include <hrcplan/state.hpp>

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

namespace hrcplan::detail {

struct GraphNode {
    TaskId origin = 0;         ///< the job task (top-level or template) it copies
    std::string name;          ///< `T4`, `T4.restore1.ask`
    std::uint32_t formula = 0; ///< root in Graph::formulas; refs are NodeIds
    NodeId serves = no_node;   ///< for a recovery copy: the task it recovers
    BlockKind kind = BlockKind::restore;
    friend bool operator==(const GraphNode&, const GraphNode&) = default;
};

struct ChoicePoint {
    NodeId owner = no_node;
    std::uint32_t at = 0;                       ///< the `|` node in Graph::formulas
    std::vector<std::uint32_t> alternatives;    ///< their roots in Graph::formulas
    std::vector<std::vector<NodeId>> exclusive; ///< E(o,i)
    std::vector<std::vector<NodeId>> entries;   ///< entry tasks of E(o,i)
    NodeId corrects = no_node;                  ///< made by the correct path of this task
    friend bool operator==(const ChoicePoint&, const ChoicePoint&) = default;
};

struct Graph {
    std::vector<GraphNode> nodes;
    std::vector<FormulaNode> formulas;
    /// For each `|` node of `formulas`, its choice point id (others: unused).
    std::vector<std::uint32_t> choice_at;
    std::vector<ChoicePoint> choices;
    std::vector<NodeId> order;                 ///< scan order (the tie-break)
    std::vector<std::uint32_t> position;       ///< per node: its index in `order`
    std::vector<std::uint32_t> rank;           ///< per node: its index in `topo`
    std::vector<NodeId> topo;                  ///< dependencies first
    std::vector<std::uint32_t> dependents_off; ///< CSR
    std::vector<NodeId> dependents;
    /// CSR per node: (choice, alternative) of every exclusive set it belongs to,
    /// and its equivalent tasks (entries of the other alternatives), sorted.
    std::vector<std::uint32_t> exclusive_off, equivalents_off;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> exclusive_of_nodes;
    std::vector<NodeId> equivalents_of_nodes;
    std::unordered_map<std::string, NodeId> by_name; ///< recovery copies (top-level: Job::find)
    NodeId final = no_node;
    /// What finishes the job: every goal done
    /// (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals). At first the
    /// final task; when a goal fails and its correct path goes around it, the exits of that path
    /// replace it.
    std::vector<NodeId> goals;

    friend bool operator==(const Graph&, const Graph&) = default;

    [[nodiscard]] FormulaView formula(NodeId n) const {
        return FormulaView(&formulas[nodes[n].formula]);
    }
    [[nodiscard]] std::uint32_t offset(FormulaView f) const {
        return static_cast<std::uint32_t>(f.data() - formulas.data());
    }
    [[nodiscard]] std::span<const std::pair<std::uint32_t, std::uint32_t>>
    exclusive_in(NodeId n) const {
        return std::span(exclusive_of_nodes)
            .subspan(exclusive_off[n], exclusive_off[n + 1] - exclusive_off[n]);
    }
    [[nodiscard]] std::span<const NodeId> equivalents(NodeId n) const {
        return std::span(equivalents_of_nodes)
            .subspan(equivalents_off[n], equivalents_off[n + 1] - equivalents_off[n]);
    }
    [[nodiscard]] std::span<const NodeId> dependents_of(NodeId n) const {
        return std::span<const NodeId>(dependents)
            .subspan(dependents_off[n], dependents_off[n + 1] - dependents_off[n]);
    }
};

/// The graph of a job before any failure. O(n + formula nodes + exclusive regions).
[[nodiscard]] Graph initial_graph(const Job& job);

/// The team clause of the level rule (docs/semantics.md#7-startable-and-the-level-rule): a needed,
/// achievable, ready equivalent of x with a higher level that another free human b could start now;
/// (e, b), or nothing.
[[nodiscard]] std::optional<std::pair<NodeId, ActorId>> better_suited_human(const State& s,
                                                                            NodeId x, ActorId a);

/// Recomputes order, topological order, dependents, choice points (keeping the
/// ids of existing ones) and exclusive sets after the graph changed.
void analyse(const Job& job, Graph& g);

/// Appends a copy of block `b`'s tasks for `served`, named
/// `<served>.<kind><k>.<local id>`; the block's tasks chain as written, a task
/// with no precedence gets `first_formula` (a root in g.formulas, or 0 = true).
/// Returns the ids of the copies, in block order.
std::vector<NodeId> insert_block(const Job& job, Graph& g, BlockId b, NodeId served, int k,
                                 std::uint32_t first_formula);

/// The copies (`ids`, as insert_block returns them) of block b's exits.
[[nodiscard]] std::vector<NodeId> block_exit_copies(const Job& job, BlockId b,
                                                    const std::vector<NodeId>& ids);

/// Appends a copy of the subtree at `root` to g.formulas, its `|` nodes new
/// choice points. Returns the new root.
std::uint32_t copy_formula(Graph& g, std::uint32_t root);

/// The formula at `root` and every exit: `phi & exit1 & ... & exitk`, appended to
/// g.formulas (a restore block's exits before the retry). Existing choice points
/// keep their ids. Returns the new root.
std::uint32_t and_with(Graph& g, std::uint32_t root, const std::vector<NodeId>& exits);

/// A copy of the formula at `old` with every ref to t replaced by
/// `(t | exit1 & ... & exitk)`, each a new choice point whose id is appended to
/// `made` (a correct block around a failed task). Returns the new root.
std::uint32_t replace_ref(Graph& g, std::uint32_t old, NodeId t, const std::vector<NodeId>& exits,
                          std::vector<std::uint32_t>& made);

/// The graph, shared: when a graph equal to `g` is alive (made by the same
/// recoveries in the same order, in any state of any run), that one, else `g` made
/// shared. A recovery makes a new graph; runs that differ only in the order of
/// other moves then share one instead of holding a copy each (hash-consing, as a
/// string pool does). Thread-safe; O(size of g) for the hash and one comparison.
[[nodiscard]] std::shared_ptr<const Graph> shared_graph(Graph g);

/// The adapted graph of a state.
[[nodiscard]] const Graph& graph_of(const State& s) noexcept;

} // namespace hrcplan::detail
