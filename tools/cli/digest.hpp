// Checksums for the journal: SHA-256 (FIPS 180-4) of the job text in the header,
// CRC-32C (Castagnoli) on every line. Small and self-contained, so that the
// command line needs no crypto library; tested against the standard vectors.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace hrcplan::cli {

/// SHA-256 of `data` as 64 lowercase hex digits.
std::string sha256_hex(std::string_view data);

/// CRC-32C of `data` (reflected, polynomial 0x82F63B78, initial and final xor ~0).
std::uint32_t crc32c(std::string_view data);

/// `crc` as 8 lowercase hex digits.
std::string hex32(std::uint32_t crc);

} // namespace hrcplan::cli
