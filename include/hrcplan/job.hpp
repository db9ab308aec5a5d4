// The job value: an immutable, validated AND/OR graph of tasks.
//
// A Job is a handle to shared, never-modified data: copying it is O(1) and two
// copies share everything (structural sharing). Task ids are interned to dense
// indices (TaskId) in definition order; recovery blocks' template tasks follow the
// top-level tasks. Precedence formulas are stored compactly in one pool of 4-byte
// nodes in prefix order. Every accessor is O(1) unless its comment says otherwise.
//
// Invariants of every Job (established by build_job): ids are unique, every
// reference resolves, exactly one top-level task is final, the dependency graph is
// acyclic, every task's actor exists, levels lie within declared ranges.
#pragma once

#include <hrcplan/diagnostics.hpp>
#include <hrcplan/spec.hpp>

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hrcplan {

using TaskId = std::uint32_t;
using ActorId = std::uint32_t;
using ResourceId = std::uint32_t;
using BlockId = std::uint32_t;
inline constexpr TaskId no_task = 0xFFFFFFFFu;
inline constexpr BlockId no_block = 0xFFFFFFFFu;

struct Actor {
    std::string name;
    ActorKind kind = ActorKind::human;
    int min_level = 1; ///< humans; robots have 1..1
    int max_level = 1;
    bool optional = false;
    SourcePos pos;
    friend bool operator==(const Actor& a, const Actor& b) {
        return a.name == b.name && a.kind == b.kind && a.min_level == b.min_level &&
               a.max_level == b.max_level && a.optional == b.optional;
    }
};

/// Who performs a task.
struct Who {
    enum class Kind : std::uint8_t { actor, any_human, any_robot };
    Kind kind = Kind::actor;
    ActorId actor = 0; ///< for Kind::actor
    friend bool operator==(const Who&, const Who&) = default;
};

/// One node of a precedence formula: 2 bits of kind, 30 bits of value. For a ref
/// the value is a TaskId; for all/any it is the number of nodes in the subtree
/// (so that the next sibling is at `this + size`).
struct FormulaNode {
    enum class Kind : std::uint8_t { ref = 0, truth = 1, all = 2, any = 3 };
    std::uint32_t bits = 1u << 30; // truth

    [[nodiscard]] Kind kind() const noexcept { return static_cast<Kind>(bits >> 30); }
    [[nodiscard]] std::uint32_t value() const noexcept { return bits & 0x3FFFFFFFu; }
    [[nodiscard]] static FormulaNode make(Kind k, std::uint32_t v) noexcept {
        return FormulaNode{(static_cast<std::uint32_t>(k) << 30) | (v & 0x3FFFFFFFu)};
    }
    friend bool operator==(const FormulaNode&, const FormulaNode&) = default;
};

/// A read-only view of one (sub)formula in a job's node pool.
class FormulaView {
  public:
    using Kind = FormulaNode::Kind;
    explicit FormulaView(const FormulaNode* node) noexcept : node_(node) {}

    [[nodiscard]] Kind kind() const noexcept { return node_->kind(); }
    [[nodiscard]] bool is_ref() const noexcept { return kind() == Kind::ref; }
    [[nodiscard]] TaskId task() const noexcept { return node_->value(); }
    /// Number of nodes of this subtree (1 for ref and truth).
    [[nodiscard]] std::uint32_t size() const noexcept {
        return kind() == Kind::all || kind() == Kind::any ? node_->value() : 1;
    }

    class iterator {
      public:
        using iterator_category = std::forward_iterator_tag;
        using value_type = FormulaView;
        using difference_type = std::ptrdiff_t;
        using pointer = void;
        using reference = FormulaView;
        iterator() = default;
        explicit iterator(const FormulaNode* n) noexcept : n_(n) {}
        FormulaView operator*() const noexcept { return FormulaView(n_); }
        iterator& operator++() noexcept {
            n_ += FormulaView(n_).size();
            return *this;
        }
        iterator operator++(int) noexcept {
            iterator old = *this;
            ++*this;
            return old;
        }
        bool operator==(const iterator&) const = default;

      private:
        const FormulaNode* n_ = nullptr;
    };
    /// Operands of all/any (empty range otherwise).
    [[nodiscard]] iterator begin() const noexcept {
        return iterator(size() > 1 ? node_ + 1 : node_ + size());
    }
    [[nodiscard]] iterator end() const noexcept { return iterator(node_ + size()); }
    [[nodiscard]] const FormulaNode* data() const noexcept { return node_; }

  private:
    const FormulaNode* node_;
};

/// Evaluates a formula with `holds(TaskId) -> bool` for references. O(size).
template <class Pred> [[nodiscard]] bool evaluate(FormulaView f, Pred&& holds) {
    switch (f.kind()) {
    case FormulaView::Kind::truth:
        return true;
    case FormulaView::Kind::ref:
        return holds(f.task());
    case FormulaView::Kind::all:
        for (FormulaView op : f)
            if (!evaluate(op, holds))
                return false;
        return true;
    case FormulaView::Kind::any:
        for (FormulaView op : f)
            if (evaluate(op, holds))
                return true;
        return false;
    }
    return false;
}

/// Calls `visit(TaskId)` for every reference in the formula, in order. O(size).
template <class F> void for_each_ref(FormulaView f, F&& visit) {
    const FormulaNode* n = f.data();
    for (std::uint32_t i = 0, size = f.size(); i < size; ++i)
        if (n[i].kind() == FormulaNode::Kind::ref)
            visit(static_cast<TaskId>(n[i].value()));
}

enum class BlockKind : std::uint8_t { restore, correct };
[[nodiscard]] std::string_view to_string(BlockKind k) noexcept;

/// A recovery block: template tasks [first, first + count) for `owner`.
struct Block {
    TaskId first = 0;
    std::uint32_t count = 0;
    TaskId owner = no_task;
    BlockKind kind = BlockKind::restore;
    friend bool operator==(const Block&, const Block&) = default;
};

class Job;
namespace detail {
struct JobData;
/// The job's data (lib/core's own representation; not a stable API).
const JobData& data_of(const Job& job) noexcept;
/// A job of built data (the builder's last step).
Job make_job(std::shared_ptr<const JobData> data);
} // namespace detail

class Job {
  public:
    /// An empty job with no task (a placeholder; every built job has a final task).
    Job();

    [[nodiscard]] std::string_view name() const noexcept;
    [[nodiscard]] SourcePos pos() const noexcept;

    [[nodiscard]] std::size_t actor_count() const noexcept;
    [[nodiscard]] const Actor& actor(ActorId a) const;
    /// O(actors).
    [[nodiscard]] std::optional<ActorId> find_actor(std::string_view name) const;
    [[nodiscard]] std::vector<ActorId> humans() const;
    [[nodiscard]] std::vector<ActorId> robots() const;

    /// All tasks: the top-level ones, then the template tasks of every block.
    [[nodiscard]] std::size_t task_count() const noexcept;
    [[nodiscard]] std::size_t top_level_count() const noexcept;
    [[nodiscard]] bool is_top_level(TaskId t) const noexcept { return t < top_level_count(); }
    /// A top-level task by id. O(log n).
    [[nodiscard]] std::optional<TaskId> find(std::string_view id) const;

    [[nodiscard]] std::string_view id(TaskId t) const;
    /// `T4` for a top-level task, `T4.restore.ask` for a template task.
    [[nodiscard]] std::string qualified_id(TaskId t) const;
    [[nodiscard]] std::string_view description(TaskId t) const;
    [[nodiscard]] Who who(TaskId t) const;
    /// `H`, `any human` or `any robot`.
    [[nodiscard]] std::string who_text(TaskId t) const;
    [[nodiscard]] bool is_human_task(TaskId t) const;
    [[nodiscard]] int level(TaskId t) const;
    [[nodiscard]] double duration(TaskId t) const;
    [[nodiscard]] int retries(TaskId t) const;
    [[nodiscard]] std::span<const ResourceId> resources(TaskId t) const;
    [[nodiscard]] FormulaView precedence(TaskId t) const;
    [[nodiscard]] TaskId final_task() const noexcept;
    [[nodiscard]] SourcePos pos(TaskId t) const;

    [[nodiscard]] BlockId restore_block(TaskId t) const;
    [[nodiscard]] BlockId correct_block(TaskId t) const;
    [[nodiscard]] BlockId block_of(TaskId t) const; ///< no_block for top-level tasks
    [[nodiscard]] std::size_t block_count() const noexcept;
    [[nodiscard]] const Block& block(BlockId b) const;
    /// The exits of a recovery block: its tasks that no other task of the block
    /// names (docs/semantics.md#9-recovery), in block order. The task the block serves waits for
    /// every one of them. O(block size + its formulas).
    [[nodiscard]] std::vector<TaskId> block_exits(BlockId b) const;

    [[nodiscard]] std::size_t resource_count() const noexcept;
    [[nodiscard]] std::string_view resource_name(ResourceId r) const;

    /// Top-level tasks, every task after all the tasks it depends on.
    [[nodiscard]] std::span<const TaskId> topological_order() const noexcept;
    /// Top-level tasks whose precedence names t (each once), in definition order.
    [[nodiscard]] std::span<const TaskId> dependents(TaskId t) const;

    /// Bytes held by this job's data (for the memory benchmark).
    [[nodiscard]] std::size_t memory_bytes() const noexcept;

    /// Same content (names, actors, tasks, formulas, recovery); positions ignored.
    friend bool operator==(const Job& a, const Job& b);

  private:
    explicit Job(std::shared_ptr<const detail::JobData> data) : data_(std::move(data)) {}
    friend const detail::JobData& detail::data_of(const Job& job) noexcept;
    friend Job detail::make_job(std::shared_ptr<const detail::JobData> data);
    std::shared_ptr<const detail::JobData> data_;
};

/// Validates a spec (ids, references, actors, final task, cycles, levels, recovery
/// blocks) and builds the job. Every broken rule is one diagnostic with the
/// position of the offending token when the spec has positions. O(n + e) plus the
/// cycle search.
[[nodiscard]] std::optional<Job> build_job(const JobSpec& spec, Diagnostics& diagnostics);

} // namespace hrcplan
