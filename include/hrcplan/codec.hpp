// An exact, compact encoding of schedule states (docs/verification.md#the-packed-frontier):
// pack() writes a state as bytes, unpack() gives back a state equal to it, derived
// data and all, so that every transition that follows gives what it gives on the
// original. The explorer holds its BFS frontier so: about 1.3 KB a state as values,
// tens of bytes packed.
#pragma once

#include <hrcplan/state.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace hrcplan {

/// Packs and unpacks the states of runs of one job. The adapted graph and the
/// scenario, which states share, are kept once in the codec's tables and named by
/// number in the bytes: a state unpacked shares them with the others, as states
/// do. Packing is thread-safe; unpack() needs no lock. clear() empties the tables
/// (the bytes packed before name nothing any more).
class StateCodec {
  public:
    StateCodec();
    ~StateCodec();
    StateCodec(const StateCodec&) = delete;
    StateCodec& operator=(const StateCodec&) = delete;

    /// Appends `s`'s bytes to `out`; returns how many.
    std::size_t pack(const State& s, std::vector<std::uint8_t>& out);
    /// The state whose bytes begin at `in`. Only bytes pack() wrote, of a codec not
    /// cleared since.
    [[nodiscard]] State unpack(const std::uint8_t* in) const;
    /// Distinct graphs and scenarios in the tables.
    [[nodiscard]] std::size_t graphs() const;
    [[nodiscard]] std::size_t scenarios() const;
    void clear();

  private:
    struct Tables;
    std::unique_ptr<Tables> t_;
};

} // namespace hrcplan
