// The machinery of the explicit-state searches (explore.cpp, failure_sets.cpp),
// not a public header: a state's canonical key packed into 32-bit words, with
// symmetry between interchangeable actors; a sharded visited set that stores the
// packed keys (exact) or 64-bit fingerprints (hash compaction); the trace
// records that turn a BFS index back into the events that reached it; and the
// process's memory, for the memory bound.
#pragma once

#include <hrcplan/scheduler.hpp>
#include <hrcplan/state.hpp>
#include <hrcplan/verify/explore.hpp>

#include <atomic>
#include <functional>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

namespace hrcplan::verify::search {

/// Interchangeable actors (docs/verification.md#symmetry-reduction): of one kind, both optional
/// or both not, with the same declared levels, and named by no task (only `any
/// human`/`any robot` reach them). Classes of two or more, in actor order.
[[nodiscard]] std::vector<std::vector<ActorId>> interchangeable_actors(const Job& job);

/// Packs the abstraction of a state (explore.hpp, state_key) into 32-bit words:
/// the recovery copies by interned name, per node status, counters, actor (when
/// running) and the decisions of the choice points in its formula, the actors
/// present and their levels, the failures and losses. With symmetry, the actors of
/// each interchangeable class are renumbered in the order of what they do (present,
/// level, the task they run), so that states differing by a permutation of such
/// actors get one key. Thread-safe.
class Packer {
  public:
    /// portable: the copies' names go into the key as text, ordered by name, so
    /// that every process of a distributed search packs a state alike (interned
    /// ids depend on the order in which a process met the names)
    /// dead_tasks: leave the tasks out that nothing reads any more (not running, not a
    /// goal, every task that names them done; docs/verification.md, "Dead tasks")
    Packer(const Job& job, bool symmetry, bool portable = false, bool dead_tasks = false);
    void pack(const State& s, std::vector<std::uint32_t>& out);
    /// Extra words appended by the caller (failure sets: the atoms used).
    [[nodiscard]] bool symmetric() const noexcept { return !classes_.empty(); }
    [[nodiscard]] const std::vector<std::vector<ActorId>>& classes() const noexcept {
        return classes_;
    }

  private:
    std::uint32_t intern(const std::string& name);
    std::vector<std::vector<ActorId>> classes_;
    std::vector<std::uint8_t> actor_bits_;
    std::uint32_t actor_width_ = 1;
    bool portable_ = false;
    bool dead_tasks_ = false;
    std::shared_mutex names_mutex_;
    std::unordered_map<std::string, std::uint32_t> names_;
};

/// A set of packed keys, in shards each behind its own lock (64 for several
/// threads, else one). Exact: the keys themselves, in an arena of 64 KB blocks,
/// and an open-addressing table of 32-bit offsets, at most 3/4 full. Compact
/// (hash compaction, as SPIN's -DHC): only a 64-bit fingerprint of each key, in
/// 65,536 buckets by its top 16 bits, each a sorted array of the other 48 bits (6
/// bytes a state, about 6.5 with the buckets' slack); two distinct states with one
/// fingerprint make the second look visited, so the search may miss states, with
/// the probability omission_probability().
class Visited {
  public:
    Visited(bool compact, unsigned threads);
    ~Visited();
    Visited(const Visited&) = delete;
    Visited& operator=(const Visited&) = delete;
    /// True when the key was not in the set (it is now).
    bool insert(std::span<const std::uint32_t> key);
    [[nodiscard]] std::size_t size() const;
    [[nodiscard]] std::size_t bytes() const;
    [[nodiscard]] bool compact() const noexcept { return compact_; }
    /// Compact: an upper bound on the probability that two of the states stored
    /// share a fingerprint (n(n-1)/2 pairs, each 2^-64); 0 when exact.
    [[nodiscard]] double omission_probability() const;

  private:
    struct Shard;
    bool compact_;
    unsigned shard_bits_;
    std::unique_ptr<Shard[]> shards_;
};

/// A BFS index's way back: its parent's index and the move, packed (2 bits of kind,
/// 30 bits of node or actor).
struct Step {
    std::uint32_t parent = 0;
    std::uint32_t move = 0;
};
enum class MoveKind : std::uint32_t { succeeded = 0, restorable = 1, non_restorable = 2, lost = 3 };
[[nodiscard]] inline std::uint32_t pack_move(MoveKind k, std::uint32_t id) noexcept {
    return (static_cast<std::uint32_t>(k) << 30) | (id & 0x3FFFFFFFu);
}
/// The event of a packed move in the state it applies to (names from the state).
[[nodiscard]] Event unpack_move(const State& s, std::uint32_t move);
/// The events from `root` (settled) to trace index i, then `last` if given, replayed
/// through the core (observe, then schedule) for their names.
[[nodiscard]] std::vector<Event> events_to(const State& root, const std::vector<Step>& trace,
                                           std::uint32_t i,
                                           std::optional<std::uint32_t> last = std::nullopt,
                                           const CoreSteps& core = {});
/// The move applied: completions and failures by node (observe_running), no names.
[[nodiscard]] Result<State> apply_move(const State& s, std::uint32_t move);

/// One level's expansion, shared by the explorer and its distributed form.
// A violation and where it was found: from the state at trace index `parent`,
// by `move` (none: at the state itself). `position` and `ordinal` order the
// findings of one level as a single-threaded search would meet them.
struct Found {
    Property property;
    std::string message;
    std::uint32_t parent;
    std::optional<std::uint32_t> move;
    std::size_t position;
    std::size_t ordinal;
    [[nodiscard]] bool before(const Found& o) const {
        return std::pair(position, ordinal) < std::pair(o.position, o.ordinal);
    }
};

/// schedule() step by step, each start checked (I1, I4, I5); what broke, if a start did.
std::optional<std::pair<Property, std::string>> settle(State& st, const CoreSteps& core = {});
/// `core`'s observe, or the core's own for the move (apply_move).
[[nodiscard]] Result<State> take_move(const State& s, std::uint32_t move, const CoreSteps& core);

/// A successor found by expand_state: settled, checked, not yet looked up.
using Emit = std::function<void(State&&, std::uint32_t move)>;

/// The environment's moves from `cur` (at trace index `index`, the `position`-th of
/// its level), each applied, settled and checked (I2, I6 and the starts), and each
/// successor given to `emit`. An end state counts in `finished` when the final task
/// is done, else it is a violation (I3 or I7). Returns the first violation.
std::optional<Found> expand_state(const Job& job, const Scenario& s, const ExploreOptions& options,
                                  const State& cur, std::uint32_t index, std::size_t position,
                                  std::size_t& finished, std::atomic<std::size_t>& transitions,
                                  const Emit& emit);

/// The process's resident and virtual memory, bytes (from /proc/self/statm; 0 when
/// it cannot be read).
struct MemoryUse {
    std::size_t resident = 0, virtual_size = 0;
};
[[nodiscard]] MemoryUse memory_use();

/// Gives freed memory back to the system (glibc's malloc_trim), so that the next
/// search is measured against the memory bound from where this one started. Does
/// nothing under AddressSanitizer, whose allocator glibc's trim must not walk.
void release_memory();

} // namespace hrcplan::verify::search
