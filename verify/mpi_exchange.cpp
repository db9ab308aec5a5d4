// Exchange over MPI_COMM_WORLD: MPI_Alltoall of the counts, then MPI_Alltoallv
// of the words, in rounds of at most 2^30 words a member so that every count and
// displacement fits MPI's int; reductions with MPI_Allreduce; MPI_Bcast.
#include "mpi_exchange.hpp"

#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace hrcplan::verify {

namespace {

void check(int rc, const char* what) {
    if (rc != MPI_SUCCESS)
        throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

class World final : public Exchange {
  public:
    World() {
        check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
        check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
    }
    int rank() const override { return rank_; }
    int size() const override { return size_; }

    std::vector<std::uint32_t>
    all_to_all(const std::vector<std::vector<std::uint32_t>>& out) override {
        const auto n = static_cast<std::size_t>(size_);
        constexpr std::size_t round = std::size_t{1} << 30; // words a member sends in one round
        std::vector<std::uint32_t> in;
        std::vector<std::size_t> sent(n, 0);
        for (;;) {
            std::vector<int> send_counts(n), recv_counts(n), send_displs(n), recv_displs(n);
            std::vector<std::uint32_t> send;
            for (std::size_t r = 0; r < n; ++r) {
                const std::size_t left = r < out.size() ? out[r].size() - sent[r] : 0;
                const std::size_t now = std::min(left, round / n + 1);
                send_displs[r] = static_cast<int>(send.size());
                send_counts[r] = static_cast<int>(now);
                if (now)
                    send.insert(send.end(), out[r].begin() + static_cast<std::ptrdiff_t>(sent[r]),
                                out[r].begin() + static_cast<std::ptrdiff_t>(sent[r] + now));
                sent[r] += now;
            }
            check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT,
                               MPI_COMM_WORLD),
                  "MPI_Alltoall");
            std::size_t total = 0;
            for (std::size_t r = 0; r < n; ++r) {
                recv_displs[r] = static_cast<int>(total);
                total += static_cast<std::size_t>(recv_counts[r]);
            }
            const std::size_t base = in.size();
            in.resize(base + total);
            check(MPI_Alltoallv(send.data(), send_counts.data(), send_displs.data(), MPI_UINT32_T,
                                in.data() + base, recv_counts.data(), recv_displs.data(),
                                MPI_UINT32_T, MPI_COMM_WORLD),
                  "MPI_Alltoallv");
            // another round while any member has more to send
            std::uint64_t more = 0;
            for (std::size_t r = 0; r < out.size(); ++r)
                more += out[r].size() - sent[r];
            if (max(more) == 0)
                break;
        }
        return in;
    }
    std::uint64_t sum(std::uint64_t v) override { return reduce(v, MPI_SUM); }
    std::uint64_t max(std::uint64_t v) override { return reduce(v, MPI_MAX); }
    std::uint64_t min(std::uint64_t v) override { return reduce(v, MPI_MIN); }
    std::vector<std::uint32_t> broadcast(std::vector<std::uint32_t> words, int from) override {
        std::uint64_t n = words.size();
        check(MPI_Bcast(&n, 1, MPI_UINT64_T, from, MPI_COMM_WORLD), "MPI_Bcast");
        if (n > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
            throw std::runtime_error("MPI: a broadcast of more than 2^31 words");
        words.resize(static_cast<std::size_t>(n));
        check(MPI_Bcast(words.data(), static_cast<int>(n), MPI_UINT32_T, from, MPI_COMM_WORLD),
              "MPI_Bcast");
        return words;
    }

  private:
    std::uint64_t reduce(std::uint64_t v, MPI_Op op) {
        std::uint64_t r = 0;
        check(MPI_Allreduce(&v, &r, 1, MPI_UINT64_T, op, MPI_COMM_WORLD), "MPI_Allreduce");
        return r;
    }
    int rank_ = 0, size_ = 1;
};

} // namespace

MpiSession::MpiSession() {
    int ready = 0;
    MPI_Initialized(&ready);
    if (!ready)
        check(MPI_Init(nullptr, nullptr), "MPI_Init");
}

MpiSession::~MpiSession() {
    int done = 0;
    MPI_Finalized(&done);
    if (!done)
        MPI_Finalize();
}

std::unique_ptr<Exchange> mpi_exchange() {
    return std::make_unique<World>();
}

} // namespace hrcplan::verify
