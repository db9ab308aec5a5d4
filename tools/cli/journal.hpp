// The journal of `hrcplan run --journal`: its format, and the reader that
// --resume trusts only after every check. Pure functions of bytes, so that the
// fuzzer and the tests drive them without files.
//
// Format 1, one JSON object a line:
//   {"journal":1,"job":NAME,"job_sha256":HEX,"scenario":{...},"max_failures":K,"crc":C}
//   {"event":...,"id":...,"crc":C}            one line per accepted event
// C is the CRC-32C (8 hex digits) of the line's text up to `,"crc":` with its
// closing `}`, preceded by the previous line's C (the header's by nothing), so
// that a changed, lost, repeated or moved line breaks the chain.
#pragma once

#include <hrcplan/scheduler.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hrcplan::cli {

inline constexpr int journal_format = 1;

/// `payload` (a JSON object's dump) with its checksum: one journal line without
/// the newline. `previous` is the CRC of the line before (0 for the header).
std::string journal_line(std::string_view payload, std::uint32_t previous, std::uint32_t& crc);

/// The header's payload.
nlohmann::json journal_header(const Job& job, std::string_view job_sha256, const Scenario& s,
                              int max_failures);

struct JournalEntry {
    Event event;
    std::optional<nlohmann::json> id;
    std::size_t line = 0;
};

struct JournalRead {
    /// Why the journal is refused, at line `error_line` (1-based); empty when it is good.
    std::string error;
    std::size_t error_line = 0;
    /// Nothing was ever accepted (empty, or a header cut before its newline): start afresh.
    bool fresh = false;
    Scenario scenario;
    int max_failures = 0;
    std::vector<JournalEntry> entries;
    /// the bytes to keep: less than the input when a torn last line is dropped
    std::size_t keep = 0;
    std::size_t torn_line = 0;  ///< the dropped line's number, or 0
    std::uint32_t last_crc = 0; ///< the CRC of the last line kept
};

/// Reads and checks a journal for `job` (whose text has SHA-256 `job_sha256`):
/// every line's checksum, the header's format, job, fingerprint and values, and
/// every event's form. Only a last line without its newline may be dropped (it
/// was never acknowledged); a complete line followed by a stray byte instead of
/// its newline is damage, not a cut.
JournalRead read_journal(const Job& job, std::string_view job_sha256, std::string_view bytes);

/// The scenario of a header (or of replay's `scenario` line), strictly: known
/// actors, each present once, every non-optional actor present, integer levels in
/// each human's range. `levels` may omit actors when `all_levels` is false.
Result<Scenario> scenario_from_json(const Job& job, const nlohmann::json& present,
                                    const nlohmann::json& levels, bool all_levels);

} // namespace hrcplan::cli
