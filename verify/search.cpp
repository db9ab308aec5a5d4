#include "search.hpp"

#include <hrcplan/detail/graph.hpp>
#include <hrcplan/scheduler.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <tuple>
#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace hrcplan::verify::search {

std::vector<std::vector<ActorId>> interchangeable_actors(const Job& job) {
    std::vector<bool> named(job.actor_count(), false);
    for (TaskId t = 0; t < job.task_count(); ++t)
        if (Who w = job.who(t); w.kind == Who::Kind::actor && w.actor < named.size())
            named[w.actor] = true;
    std::vector<std::vector<ActorId>> classes;
    std::vector<bool> placed(job.actor_count(), false);
    for (ActorId a = 0; a < job.actor_count(); ++a) {
        if (named[a] || placed[a])
            continue;
        std::vector<ActorId> cls{a};
        const Actor& x = job.actor(a);
        for (ActorId b = a + 1; b < job.actor_count(); ++b) {
            const Actor& y = job.actor(b);
            if (!named[b] && !placed[b] && x.kind == y.kind && x.optional == y.optional &&
                x.min_level == y.min_level && x.max_level == y.max_level) {
                cls.push_back(b);
                placed[b] = true;
            }
        }
        if (cls.size() > 1)
            classes.push_back(std::move(cls));
    }
    return classes;
}

namespace {

struct Bits {
    std::vector<std::uint32_t>& out;
    std::uint64_t acc = 0;
    unsigned n = 0;
    // width <= 32; n < 32 before and after (inlined: it runs a few dozen times a key)
    [[gnu::always_inline]] inline void put(std::uint32_t v, unsigned width) {
        const std::uint64_t masked = v & ((std::uint64_t{1} << width) - 1);
        acc |= masked << n;
        n += width;
        if (n >= 32) {
            out.push_back(static_cast<std::uint32_t>(acc));
            acc >>= 32;
            n -= 32;
        }
    }
    [[gnu::always_inline]] inline void small(std::uint32_t v) {
        if (v < 15) {
            put(v, 4);
        } else {
            put(15, 4);
            put(v, 32);
        }
    }
    void flush() { // a closing 1 bit: keys of different bit lengths never share their words
        put(1, 1);
        if (n > 0)
            out.push_back(static_cast<std::uint32_t>(acc));
        acc = 0;
        n = 0;
    }
};

} // namespace

Packer::Packer(const Job& job, bool symmetry, bool portable, bool dead_tasks)
    : portable_(portable), dead_tasks_(dead_tasks) {
    if (symmetry)
        classes_ = interchangeable_actors(job);
    while ((1u << actor_width_) < job.actor_count())
        ++actor_width_;
}

std::uint32_t Packer::intern(const std::string& name) {
    {
        std::shared_lock lock(names_mutex_);
        if (auto it = names_.find(name); it != names_.end())
            return it->second;
    }
    std::unique_lock lock(names_mutex_);
    return names_.emplace(name, static_cast<std::uint32_t>(names_.size())).first->second;
}

namespace {

// What one pack needs besides the key, kept per thread between packs so that a key
// costs no allocation once the buffers have grown
struct PackScratch {
    std::vector<Status> status;     // per node, read once from the persistent vector
    std::vector<std::uint8_t> dead; // per node: 1 dead (empty: the reduction is off)
    std::vector<std::pair<std::uint32_t, NodeId>> copies;
    std::vector<ActorId> rename, slot;
    std::vector<std::tuple<bool, int, std::uint32_t, ActorId>> sig;
};

PackScratch& pack_scratch() {
    thread_local PackScratch scratch;
    return scratch;
}

} // namespace

void Packer::pack(const State& s, std::vector<std::uint32_t>& out) {
    out.clear();
    const detail::Graph& g = detail::graph_of(s);
    const Job& job = s.job();
    const std::uint32_t top = static_cast<std::uint32_t>(job.top_level_count());
    const std::uint32_t n = static_cast<std::uint32_t>(s.node_count());
    PackScratch& scratch = pack_scratch();
    std::vector<Status>& status = scratch.status;
    status.resize(n);
    for (NodeId x = 0; x < n; ++x)
        status[x] = s.status(x);
    // dead tasks (docs/verification.md, "Dead tasks"): not running, not a goal, and
    // every task whose formula names them done, failed or dead itself. Nothing the
    // core does from here on reads them, so they are left out of the key. Readers
    // first: the reverse of a topological order.
    std::vector<std::uint8_t>& dead = scratch.dead;
    dead.clear();
    if (dead_tasks_) {
        dead.assign(n, 0);
        for (auto it = g.topo.rbegin(); it != g.topo.rend(); ++it) {
            const NodeId x = *it;
            if (status[x] == Status::running ||
                std::find(g.goals.begin(), g.goals.end(), x) != g.goals.end())
                continue;
            bool read_no_more = true;
            for (NodeId r : g.dependents_of(x))
                if (!(status[r] == Status::done || status[r] == Status::failed || dead[r])) {
                    read_no_more = false;
                    break;
                }
            dead[x] = read_no_more ? 1 : 0;
        }
    }
    auto is_dead = [&](NodeId x) { return !dead.empty() && dead[x]; };
    // canonical order: the job's tasks by id, then the live copies by interned name
    // (or, portable, by the names themselves: the same in every process)
    std::vector<std::pair<std::uint32_t, NodeId>>& copies = scratch.copies;
    copies.clear();
    if (portable_) {
        std::vector<std::pair<std::string_view, NodeId>> named;
        for (NodeId x = top; x < n; ++x)
            if (!is_dead(x))
                named.emplace_back(g.nodes[x].name, x);
        std::sort(named.begin(), named.end());
        for (std::size_t i = 0; i < named.size(); ++i)
            copies.emplace_back(static_cast<std::uint32_t>(i), named[i].second);
    } else {
        for (NodeId x = top; x < n; ++x)
            if (!is_dead(x))
                copies.emplace_back(intern(g.nodes[x].name), x);
        std::sort(copies.begin(), copies.end());
    }
    auto canonical = [&](NodeId x) -> std::uint32_t {
        if (x < top)
            return x;
        auto it = std::find_if(copies.begin(), copies.end(),
                               [&](const auto& c) { return c.second == x; });
        return top + static_cast<std::uint32_t>(it - copies.begin());
    };
    // actors: identity, or renumbered within each interchangeable class
    const Scenario& sc = s.scenario();
    const std::size_t actors = sc.present.size();
    // rename[a]: a's canonical id; slot[c]: who has id c
    std::vector<ActorId>& rename = scratch.rename;
    std::vector<ActorId>& slot = scratch.slot;
    rename.resize(actors);
    slot.resize(actors);
    for (ActorId a = 0; a < actors; ++a)
        rename[a] = slot[a] = a;
    for (const auto& cls : classes_) {
        auto& sig = scratch.sig;
        sig.clear();
        for (ActorId a : cls) {
            NodeId busy = s.busy_with(a);
            sig.emplace_back(sc.present[a], sc.level[a],
                             busy == no_node ? 0xFFFFFFFFu : canonical(busy), a);
        }
        std::sort(sig.begin(), sig.end());
        for (std::size_t k = 0; k < cls.size(); ++k) {
            rename[std::get<3>(sig[k])] = cls[k];
            slot[cls[k]] = std::get<3>(sig[k]);
        }
    }
    Bits b{out};
    b.small(static_cast<std::uint32_t>(copies.size()));
    for (const auto& c : copies)
        if (portable_) {
            const std::string& name = g.nodes[c.second].name;
            b.small(static_cast<std::uint32_t>(name.size()));
            for (char ch : name)
                b.put(static_cast<unsigned char>(ch), 8);
        } else {
            b.small(c.first);
        }
    auto node = [&](NodeId x) {
        if (!dead.empty()) {
            b.put(dead[x] ? 1 : 0, 1);
            if (dead[x])
                return;
        }
        const TaskRun& r = s.run(x);
        b.put(static_cast<std::uint32_t>(r.status), 2);
        // a done or failed task never runs again: its counters and decisions are
        // read no more, only its status (by the formulas that name it)
        if (dead_tasks_ && (r.status == Status::done || r.status == Status::failed))
            return;
        if (r.failures == 0 && r.restores == 0 && r.corrections == 0) {
            b.put(0, 1);
        } else {
            b.put(1, 1);
            b.small(r.failures);
            b.small(r.restores);
            b.small(r.corrections);
        }
        if (r.status == Status::running)
            b.put(rename[r.actor], actor_width_);
        const std::uint32_t root = g.nodes[x].formula;
        const std::uint32_t size = FormulaView(&g.formulas[root]).size();
        for (std::uint32_t i = 0; i < size; ++i)
            if (g.formulas[root + i].kind() == FormulaNode::Kind::any)
                b.small(
                    static_cast<std::uint32_t>(s.decision(g.choice_at[root + i]).alternative + 1));
    };
    for (NodeId x = 0; x < top && x < n; ++x)
        node(x);
    for (const auto& c : copies)
        node(c.second);
    for (ActorId c = 0; c < actors; ++c) {
        b.put(sc.present[slot[c]] ? 1 : 0, 1);
        b.small(static_cast<std::uint32_t>(sc.level[slot[c]]));
    }
    b.small(static_cast<std::uint32_t>(s.failures()));
    b.small(static_cast<std::uint32_t>(s.loss_failures()));
    b.flush();
}

// ------------------------------------------------------------------ visited

namespace {

inline std::uint64_t mix(std::uint64_t x) {
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    x ^= x >> 31;
    return x;
}

std::uint64_t hash_words(std::span<const std::uint32_t> key) {
    std::uint64_t h = 0x9E3779B97F4A7C15ull ^ key.size();
    std::size_t i = 0;
    for (; i + 1 < key.size(); i += 2)
        h = mix(h ^ (static_cast<std::uint64_t>(key[i]) |
                     (static_cast<std::uint64_t>(key[i + 1]) << 32)));
    if (i < key.size())
        h = mix(h ^ key[i] ^ 0x5555555500000000ull);
    return mix(h + 0x632BE59BD9B4E019ull);
}

constexpr std::uint32_t block_words =
    1u << 14; // 64 KB blocks: no copying as the arena grows, little slack

} // namespace

// Compact: a shard's fingerprints are split by their next `bits` bits into 2^bits
// buckets, each a sorted array of the remaining bits, in as few whole bytes as they
// take (8 at first, 7 from 2^8 buckets on, 6 from 2^16). When the buckets hold 256
// entries on average they split in two by the top stored bit, so a bucket's index
// always carries the bits it does not store: every 64 bits still count (the same
// omission probability), at about a sixteenth more than the stored width a state.
constexpr std::size_t bucket_fill = 256;
constexpr unsigned most_bucket_bits = 26;

struct Bucket {
    std::unique_ptr<std::uint8_t[]> data; ///< `size` remainders, ascending, `width` bytes each
    std::uint32_t size = 0, cap = 0;
    [[nodiscard]] std::uint64_t at(std::uint32_t i, unsigned width) const {
        std::uint64_t v = 0;
        std::memcpy(&v, data.get() + std::size_t{i} * width, width); // little endian
        return v;
    }
    void put(std::uint32_t i, std::uint64_t r, unsigned width) {
        std::memcpy(data.get() + std::size_t{i} * width, &r, width);
    }
    void reserve(std::uint32_t n, unsigned width) {
        cap = n;
        data = std::make_unique<std::uint8_t[]>(std::size_t{n} * width);
    }
    /// True when r was not there (it is now).
    bool insert(std::uint64_t r, unsigned width) {
        std::uint32_t lo = 0, hi = size;
        while (lo < hi) {
            const std::uint32_t mid = lo + (hi - lo) / 2;
            const std::uint64_t v = at(mid, width);
            if (v == r)
                return false;
            if (v < r)
                lo = mid + 1;
            else
                hi = mid;
        }
        const std::size_t before = std::size_t{lo} * width, after = std::size_t{size - lo} * width;
        if (size == cap) {
            const std::uint32_t bigger = cap + std::max<std::uint32_t>(4, cap / 8);
            auto grown = std::make_unique<std::uint8_t[]>(std::size_t{bigger} * width);
            if (size) {
                std::memcpy(grown.get(), data.get(), before);
                std::memcpy(grown.get() + before + width, data.get() + before, after);
            }
            data = std::move(grown);
            cap = bigger;
        } else {
            std::memmove(data.get() + before + width, data.get() + before, after);
        }
        put(lo, r, width);
        ++size;
        return true;
    }
    /// What it holds on the heap: the entries, rounded as malloc rounds, and its header.
    [[nodiscard]] std::size_t bytes(unsigned width) const {
        return cap ? (std::size_t{cap} * width + 15) / 16 * 16 + 16 : 0;
    }
};

struct Visited::Shard {
    std::mutex mutex;
    std::vector<std::unique_ptr<std::uint32_t[]>> blocks; ///< exact: [length, words...] per key
    std::uint32_t used = block_words;                     ///< words used in the last block
    std::vector<std::uint32_t> slots;                     ///< exact: arena offset + 1; 0 empty
    std::vector<Bucket> buckets; ///< compact: 2^bits, by the bits after the shard's
    unsigned bits = 0;
    unsigned stored = 64; ///< compact: the bits a bucket keeps of each fingerprint
    std::size_t count = 0;
    [[nodiscard]] unsigned width() const { return (stored + 7) / 8; }
    void split();
    [[nodiscard]] const std::uint32_t* at(std::uint32_t off) const {
        return blocks[off / block_words].get() + off % block_words;
    }
};

Visited::Visited(bool compact, unsigned threads)
    : compact_(compact), shard_bits_(threads > 1 ? 6 : 0),
      shards_(new Shard[std::size_t{1} << shard_bits_]) {
    if (compact_)
        for (std::size_t i = 0; i < (std::size_t{1} << shard_bits_); ++i) {
            shards_[i].buckets.resize(1);
            shards_[i].stored = 64 - shard_bits_;
        }
}

// every bucket in two by the top bit it stores: those without it first (the array is
// ascending), and the bit leaves the entries, which may then take a byte less
void Visited::Shard::split() {
    const unsigned old_width = width();
    const std::uint64_t top = std::uint64_t{1} << (stored - 1);
    --stored;
    ++bits;
    const unsigned new_width = width();
    std::vector<Bucket> halves(buckets.size() * 2);
    for (std::size_t i = 0; i < buckets.size(); ++i) {
        const Bucket& b = buckets[i];
        std::uint32_t cut = 0;
        while (cut < b.size && !(b.at(cut, old_width) & top))
            ++cut;
        Bucket& low = halves[2 * i];
        Bucket& high = halves[2 * i + 1];
        const auto room = [](std::uint32_t n) { return n + std::max<std::uint32_t>(4, n / 8); };
        low.reserve(room(cut), new_width);
        high.reserve(room(b.size - cut), new_width);
        for (std::uint32_t k = 0; k < cut; ++k)
            low.put(low.size++, b.at(k, old_width), new_width);
        for (std::uint32_t k = cut; k < b.size; ++k)
            high.put(high.size++, b.at(k, old_width) & (top - 1), new_width);
    }
    buckets.swap(halves);
}
Visited::~Visited() = default;

bool Visited::insert(std::span<const std::uint32_t> key) {
    const std::uint64_t h = hash_words(key);
    Shard& sh = shards_[shard_bits_ ? h >> (64 - shard_bits_) : 0];
    std::lock_guard lock(sh.mutex);
    if (compact_) {
        if (sh.count >= sh.buckets.size() * bucket_fill && sh.bits < most_bucket_bits)
            sh.split();
        const std::uint64_t below =
            sh.stored == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << sh.stored) - 1;
        const std::uint64_t bucket =
            sh.bits == 0 ? 0 : (h & (~std::uint64_t{0} >> shard_bits_)) >> sh.stored;
        const bool fresh = sh.buckets[bucket].insert(h & below, sh.width());
        sh.count += fresh;
        return fresh;
    }
    auto key_at = [&](std::uint32_t off) {
        const std::uint32_t* p = sh.at(off);
        return std::span<const std::uint32_t>(p + 1, p[0]);
    };
    if ((sh.count + 1) * 4 > sh.slots.size() * 3) {
        std::vector<std::uint32_t> bigger(std::max<std::size_t>(16, sh.slots.size() * 2), 0);
        const std::size_t mask = bigger.size() - 1;
        for (std::uint32_t s : sh.slots) {
            if (!s)
                continue;
            std::size_t i = hash_words(key_at(s - 1)) & mask;
            while (bigger[i])
                i = (i + 1) & mask;
            bigger[i] = s;
        }
        sh.slots.swap(bigger);
    }
    const std::size_t mask = sh.slots.size() - 1;
    for (std::size_t i = h & mask;; i = (i + 1) & mask) {
        if (sh.slots[i] == 0) {
            const auto need = static_cast<std::uint32_t>(key.size() + 1);
            if (need > block_words)
                throw std::length_error("a state key longer than an arena block");
            if (sh.used + need > block_words) {
                sh.blocks.push_back(std::make_unique<std::uint32_t[]>(block_words));
                sh.used = 0;
            }
            const auto off =
                static_cast<std::uint32_t>((sh.blocks.size() - 1) * block_words + sh.used);
            std::uint32_t* p = sh.blocks.back().get() + sh.used;
            p[0] = static_cast<std::uint32_t>(key.size());
            std::copy(key.begin(), key.end(), p + 1);
            sh.used += need;
            sh.slots[i] = off + 1;
            ++sh.count;
            return true;
        }
        if (std::ranges::equal(key_at(sh.slots[i] - 1), key))
            return false;
    }
}

std::size_t Visited::size() const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < (std::size_t{1} << shard_bits_); ++i) {
        std::lock_guard lock(shards_[i].mutex);
        n += shards_[i].count;
    }
    return n;
}

std::size_t Visited::bytes() const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < (std::size_t{1} << shard_bits_); ++i) {
        std::lock_guard lock(shards_[i].mutex);
        n += shards_[i].blocks.size() * block_words * 4 + shards_[i].slots.capacity() * 4 +
             shards_[i].buckets.capacity() * sizeof(Bucket);
        for (const Bucket& b : shards_[i].buckets)
            n += b.bytes(shards_[i].width());
    }
    return n;
}

double Visited::omission_probability() const {
    if (!compact_)
        return 0;
    const double n = static_cast<double>(size());
    return std::min(1.0, n * (n - 1) / 2 * std::ldexp(1.0, -64));
}

Event unpack_move(const State& s, std::uint32_t move) {
    const std::uint32_t id = move & 0x3FFFFFFFu;
    switch (static_cast<MoveKind>(move >> 30)) {
    case MoveKind::succeeded:
        return Succeeded{std::string(node_name(s, id))};
    case MoveKind::restorable:
        return Failed{std::string(node_name(s, id)), FailureKind::restorable};
    case MoveKind::non_restorable:
        return Failed{std::string(node_name(s, id)), FailureKind::non_restorable};
    case MoveKind::lost:
        return ActorLost{s.job().actor(id).name};
    }
    return Succeeded{};
}

std::vector<Event> events_to(const State& root, const std::vector<Step>& trace, std::uint32_t i,
                             std::optional<std::uint32_t> last, const CoreSteps& core) {
    std::vector<std::uint32_t> moves;
    for (; i != 0; i = trace[i].parent)
        moves.push_back(trace[i].move);
    std::reverse(moves.begin(), moves.end());
    if (last)
        moves.push_back(*last);
    std::vector<Event> events;
    State st = root;
    for (std::uint32_t m : moves) {
        events.push_back(unpack_move(st, m));
        auto next = core.observe ? core.observe(st, events.back()) : observe(st, events.back());
        if (!next.ok())
            break;
        if (core.step || core.observe) {
            st = std::move(next).value();
            (void)settle(st, core); // what it breaks was found; the names are what count here
        } else {
            st = schedule(next.value()).state;
        }
    }
    return events;
}

Result<State> take_move(const State& s, std::uint32_t move, const CoreSteps& core) {
    return core.observe ? core.observe(s, unpack_move(s, move)) : apply_move(s, move);
}

Result<State> apply_move(const State& s, std::uint32_t move) {
    const std::uint32_t id = move & 0x3FFFFFFFu;
    switch (static_cast<MoveKind>(move >> 30)) {
    case MoveKind::succeeded:
        return observe_running(s, id);
    case MoveKind::restorable:
        return observe_running(s, id, FailureKind::restorable);
    case MoveKind::non_restorable:
        return observe_running(s, id, FailureKind::non_restorable);
    case MoveKind::lost:
        return observe(s, ActorLost{s.job().actor(id).name});
    }
    return InputError{"not a move"};
}

MemoryUse memory_use() {
    std::ifstream in("/proc/self/statm");
    std::size_t pages = 0, resident = 0;
    if (!(in >> pages >> resident))
        return {};
    const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
    return {resident * page, pages * page};
}

// AddressSanitizer replaces malloc, and glibc's malloc_trim then walks an arena
// that was never set up (a SEGV seen in CI): under a sanitizer, keep the memory.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define HRCPLAN_SANITIZED_ALLOCATOR 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) ||                         \
    __has_feature(thread_sanitizer)
#define HRCPLAN_SANITIZED_ALLOCATOR 1
#endif
#endif

void release_memory() {
#if defined(__GLIBC__) && !defined(HRCPLAN_SANITIZED_ALLOCATOR)
    malloc_trim(0);
#endif
}

} // namespace hrcplan::verify::search
