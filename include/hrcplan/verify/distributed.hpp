// One explorer search spread over several processes (the Open MPI mode:
// docs/verification.md#several-processes-several-machines---mpi-open-mpi). The search is the
// explorer's own, level by level; each state belongs to one process, chosen by the hash of its
// packed key; each process expands the states it owns and sends every successor it does not own to
// its owner, with the moves that reach it from the start, so that the owner can rebuild it through
// the core. Termination is a level with no new state in any process, agreed by a reduction after
// the level's exchange.
//
// The transport is an Exchange: the Open MPI one is mpi_exchange() (the
// hrcplan_verify_mpi library, built when Open MPI is found); single_exchange()
// is the trivial group of one process.
#pragma once

#include <hrcplan/verify/explore.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hrcplan::verify {

/// A group of processes that run one search together. Every member calls each
/// collective operation in the same order (as MPI requires).
class Exchange {
  public:
    virtual ~Exchange() = default;
    [[nodiscard]] virtual int rank() const = 0;
    [[nodiscard]] virtual int size() const = 0;
    /// Sends `out[r]` to member r (out has size() entries) and returns what every
    /// member sent to this one, in rank order.
    virtual std::vector<std::uint32_t>
    all_to_all(const std::vector<std::vector<std::uint32_t>>& out) = 0;
    virtual std::uint64_t sum(std::uint64_t v) = 0;
    virtual std::uint64_t max(std::uint64_t v) = 0;
    virtual std::uint64_t min(std::uint64_t v) = 0;
    /// Member `from`'s words, on every member.
    virtual std::vector<std::uint32_t> broadcast(std::vector<std::uint32_t> words, int from) = 0;
};

/// The group of this process alone.
[[nodiscard]] std::unique_ptr<Exchange> single_exchange();

/// explore(), by every member of `group` together: each calls it with the same
/// job, scenario and options, and each gets the same result (verdict, states,
/// transitions, counterexample). Without reductions that differ, the state count
/// is the one-process count: the states are partitioned, not approximated. The
/// counterexample is a shortest one (breadth first), from the lowest-ranked
/// member that met a violation at the shallowest level. memory_bytes is the
/// largest member's; threads is 1 (each member is one worker).
[[nodiscard]] ExploreResult explore_distributed(const Job& job, const Scenario& s,
                                                const ExploreOptions& options, Exchange& group);

} // namespace hrcplan::verify
