/// @file
/// Checksums of the runtime journal: SHA-256 (FIPS 180-4) of the job text, which
/// the journal's header names, and CRC-32C (Castagnoli), which chains its lines.
/// Small and self-contained (no crypto library); tested against the standard
/// vectors.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace hrcplan::runtime {

/// SHA-256 of `data` as 64 lowercase hex digits. O(size).
[[nodiscard]] std::string sha256_hex(std::string_view data);

/// CRC-32C of `data` (reflected, polynomial 0x82F63B78, initial and final xor ~0). O(size).
[[nodiscard]] std::uint32_t crc32c(std::string_view data);

/// `crc` as 8 lowercase hex digits.
[[nodiscard]] std::string hex32(std::uint32_t crc);

} // namespace hrcplan::runtime
