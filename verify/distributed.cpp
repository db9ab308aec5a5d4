// The explorer's search over a group of processes (distributed.hpp). Level by
// level, as explore(): each member expands the states it owns, keeps the
// successors it owns itself, and sends the others to their owners as
// [key size, key..., path size, path...] records (the path: the packed moves from
// the start). An owner rebuilds a new state from its path through the core.
// After the exchange a sum over the members says whether any level is left:
// nothing is in flight then, so this is termination, detected exactly.
#include <hrcplan/scheduler.hpp>
#include <hrcplan/verify/distributed.hpp>

#include "search.hpp"

#include <algorithm>
#include <chrono>
#include <span>

namespace hrcplan::verify {

namespace {

class Single final : public Exchange {
  public:
    int rank() const override { return 0; }
    int size() const override { return 1; }
    std::vector<std::uint32_t>
    all_to_all(const std::vector<std::vector<std::uint32_t>>& out) override {
        return out.empty() ? std::vector<std::uint32_t>{} : out[0];
    }
    std::uint64_t sum(std::uint64_t v) override { return v; }
    std::uint64_t max(std::uint64_t v) override { return v; }
    std::uint64_t min(std::uint64_t v) override { return v; }
    std::vector<std::uint32_t> broadcast(std::vector<std::uint32_t> words, int) override {
        return words;
    }
};

// which member owns a key: a 64-bit mix of its words (FNV-1a, then a finaliser)
int owner_of(std::span<const std::uint32_t> key, int members) {
    std::uint64_t h = 1469598103934665603ull;
    for (std::uint32_t w : key) {
        h ^= w;
        h *= 1099511628211ull;
    }
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    return static_cast<int>(h % static_cast<std::uint64_t>(members));
}

struct Owned {
    State state;
    std::vector<std::uint32_t> path; ///< the moves from the start
};

// a message text as words (4 bytes each, the length first), and back
void put_text(std::vector<std::uint32_t>& w, const std::string& text) {
    w.push_back(static_cast<std::uint32_t>(text.size()));
    for (std::size_t i = 0; i < text.size(); i += 4) {
        std::uint32_t v = 0;
        for (std::size_t k = 0; k < 4 && i + k < text.size(); ++k)
            v |= static_cast<std::uint32_t>(static_cast<unsigned char>(text[i + k])) << (8 * k);
        w.push_back(v);
    }
}
std::string get_text(const std::vector<std::uint32_t>& w, std::size_t& at) {
    const std::size_t n = w.at(at++);
    std::string text;
    for (std::size_t i = 0; i < n; i += 4) {
        const std::uint32_t v = w.at(at++);
        for (std::size_t k = 0; k < 4 && i + k < n; ++k)
            text += static_cast<char>((v >> (8 * k)) & 0xFF);
    }
    return text;
}

} // namespace

std::unique_ptr<Exchange> single_exchange() {
    return std::make_unique<Single>();
}

ExploreResult explore_distributed(const Job& job, const Scenario& s, const ExploreOptions& options,
                                  Exchange& group) {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    const int members = std::max(1, group.size()), me = group.rank();
    ExploreResult result;
    result.scenario = s;
    result.compact = options.compact;
    result.threads = 1;
    StartOptions so;
    so.max_failures = options.max_failures;
    auto started = start(job, s, so);
    if (!started.ok()) { // the same on every member: nothing to agree on
        result.violation = Counterexample{Property::safety, started.error().message, s, {}};
        return result;
    }
    State root = started.value();
    if (auto bad = search::settle(root)) {
        result.violation = Counterexample{bad->first, bad->second, s, {}};
        return result;
    }
    search::Packer packer(job, options.symmetry,
                          /*portable=*/true, // one key for a state in every process
                          options.dead_tasks);
    result.symmetry_classes = packer.classes().size();
    result.dead_tasks = options.dead_tasks;
    search::Visited visited(options.compact, 1);
    const std::size_t memory_bound =
        options.max_memory ? options.max_memory : default_memory_bound();
    const std::size_t resident_at_start = search::memory_use().resident;
    std::size_t peak = resident_at_start;

    std::vector<Owned> frontier;
    std::vector<std::uint32_t> key;
    packer.pack(root, key);
    if (owner_of(key, members) == me) {
        visited.insert(key);
        frontier.push_back({root, {}});
    }
    std::atomic<std::size_t> transitions{0};
    std::size_t finished_here = 0, depth = 0;
    std::string stopped;
    for (;;) {
        std::vector<Owned> next;
        std::vector<std::vector<std::uint32_t>> outbox(static_cast<std::size_t>(members));
        std::optional<search::Found> found;
        std::size_t found_at = 0;
        bool over_bound = false;
        for (std::size_t p = 0; p < frontier.size() && !found && !over_bound; ++p) {
            const Owned& item = frontier[p];
            found = search::expand_state(
                job, s, options, item.state, 0, p, finished_here, transitions,
                [&](State&& st, std::uint32_t m) {
                    packer.pack(st, key);
                    const int owner = owner_of(key, members);
                    if (owner == me) {
                        if (visited.insert(key)) {
                            Owned o{std::move(st), item.path};
                            o.path.push_back(m);
                            next.push_back(std::move(o));
                        }
                        return;
                    }
                    auto& box = outbox[static_cast<std::size_t>(owner)];
                    box.push_back(static_cast<std::uint32_t>(key.size()));
                    box.insert(box.end(), key.begin(), key.end());
                    box.push_back(static_cast<std::uint32_t>(item.path.size() + 1));
                    box.insert(box.end(), item.path.begin(), item.path.end());
                    box.push_back(m);
                });
            found_at = p;
            if ((p & 255) == 255 || p + 1 == frontier.size()) { // and once a level
                peak = std::max(peak, search::memory_use().resident);
                over_bound =
                    peak > memory_bound ||
                    (options.max_states &&
                     visited.size() * static_cast<std::size_t>(members) > options.max_states) ||
                    Clock::now() >= options.deadline;
            }
        }
        // a violation at this level: the lowest member that met one tells the others
        const auto first =
            group.min(found ? static_cast<std::uint64_t>(me) : static_cast<std::uint64_t>(members));
        if (first < static_cast<std::uint64_t>(members)) {
            std::vector<std::uint32_t> words;
            if (static_cast<std::uint64_t>(me) == first) {
                words.push_back(static_cast<std::uint32_t>(found->property));
                put_text(words, found->message);
                const auto& path = frontier[found_at].path;
                words.push_back(static_cast<std::uint32_t>(path.size()));
                words.insert(words.end(), path.begin(), path.end());
                words.push_back(found->move ? 1 : 0);
                words.push_back(found->move.value_or(0));
            }
            words = group.broadcast(std::move(words), static_cast<int>(first));
            std::size_t at = 0;
            const auto property = static_cast<Property>(words.at(at++));
            std::string message = get_text(words, at);
            const std::size_t n = words.at(at++);
            std::vector<search::Step> trace{
                {0, 0}}; // the path as a trace: index i + 1 after move i
            for (std::size_t i = 0; i < n; ++i)
                trace.push_back({static_cast<std::uint32_t>(i), words.at(at++)});
            const bool has_move = words.at(at++) != 0;
            const std::uint32_t move = words.at(at++);
            result.violation = Counterexample{
                property, std::move(message), s,
                search::events_to(root, trace, static_cast<std::uint32_t>(n),
                                  has_move ? std::optional<std::uint32_t>(move) : std::nullopt)};
            break;
        }
        if (group.max(over_bound ? 1 : 0)) {
            result.complete = false;
            stopped = "the memory, state or time bound, in some process (--max-memory, --max-time)";
            break;
        }
        // the successors to their owners; the new ones rebuilt from their paths
        const std::vector<std::uint32_t> incoming = group.all_to_all(outbox);
        outbox.clear();
        for (std::size_t at = 0; at < incoming.size();) {
            const std::size_t k = incoming[at++];
            std::span<const std::uint32_t> their_key(incoming.data() + at, k);
            at += k;
            const std::size_t n = incoming[at++];
            std::span<const std::uint32_t> path(incoming.data() + at, n);
            at += n;
            if (!visited.insert(their_key))
                continue;
            State st = root;
            for (std::uint32_t m : path)
                st = schedule(search::apply_move(st, m).value()).state; // moves the sender applied
            next.push_back({std::move(st), std::vector<std::uint32_t>(path.begin(), path.end())});
        }
        frontier = std::move(next);
        const std::uint64_t left = group.sum(frontier.size());
        const std::uint64_t states = group.sum(visited.size());
        if (options.progress && me == 0)
            options.progress(
                ExploreProgress{static_cast<std::size_t>(states), transitions.load(), depth,
                                std::chrono::duration<double>(Clock::now() - t0).count(),
                                search::memory_use().resident});
        if (left == 0)
            break;
        result.max_depth = ++depth;
    }
    peak = std::max(peak, search::memory_use().resident);
    result.stopped = stopped;
    result.states = static_cast<std::size_t>(group.sum(visited.size()));
    result.transitions = static_cast<std::size_t>(group.sum(transitions.load()));
    result.finished = static_cast<std::size_t>(group.sum(finished_here));
    result.stored_bytes = static_cast<std::size_t>(group.sum(visited.bytes()));
    // each member's fingerprints are apart from the others': the sum of the members'
    // n(n-1)/2 pairs is at most the whole search's N(N-1)/2
    if (options.compact) {
        const double n = static_cast<double>(result.states);
        result.omission_probability = n * (n - 1) / 2 / 18446744073709551616.0;
    }
    result.memory_bytes = static_cast<std::size_t>(
        group.max(peak > resident_at_start ? peak - resident_at_start : 0));
    result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return result;
}

} // namespace hrcplan::verify
