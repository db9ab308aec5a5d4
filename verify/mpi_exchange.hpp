// The Open MPI transport of a distributed search (distributed.hpp): the members
// are MPI_COMM_WORLD's processes. Built only when Open MPI is found
// (HRCPLAN_HAVE_MPI); the command line's `verify --mpi` uses it.
#pragma once

#include <hrcplan/verify/distributed.hpp>

#include <memory>

namespace hrcplan::verify {

/// MPI_Init on construction (a process started without mpirun is a group of
/// one), MPI_Finalize on destruction. One a process.
class MpiSession {
  public:
    MpiSession();
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
};

/// MPI_COMM_WORLD as an Exchange; needs a live MpiSession.
[[nodiscard]] std::unique_ptr<Exchange> mpi_exchange();

} // namespace hrcplan::verify
