/// @file
/// The runtime journal: its format, the reader that a resume trusts only after
/// every check, and the file a Cell appends to.
///
/// Format 1, one JSON object a line:
///
///     {"journal":1,"job":NAME,"job_sha256":HEX,"scenario":{...},"max_failures":K,"crc":C}
///     {"event":...,"id":...,"crc":C}            one line per accepted event
///
/// C is the CRC-32C (8 hex digits) of the line's text up to `,"crc":` with its
/// closing `}`, preceded by the previous line's C (the header's by nothing), so
/// that a changed, lost, repeated or moved line breaks the chain. The reader is
/// a pure function of bytes (the fuzzer and the tests drive it without files).
#pragma once

#include <hrcplan/runtime/types.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hrcplan::runtime {

/// write(2) until every byte of `text` is written to `fd`: EINTR is retried, a
/// write of nothing is EIO. False with errno set otherwise. No fsync: the journal
/// and hrcplan's output files sync after it.
[[nodiscard]] bool write_fully(int fd, std::string_view text);

/// The format this hrcplan writes and reads.
inline constexpr int journal_format = 1;

/// `payload` (a JSON object's text) with its checksum: one journal line without
/// the newline. `previous` is the CRC of the line before (0 for the header);
/// `crc` is set to this line's. O(size).
[[nodiscard]] std::string journal_line(std::string_view payload, std::uint32_t previous,
                                       std::uint32_t& crc);

/// One accepted event of a journal, at its line (1-based).
struct JournalEntry {
    Event event;
    std::optional<EventId> id;
    std::size_t line = 0;
};

/// What read_journal() found.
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
/// every event's form, and that no id is there twice. Only a last line without
/// its newline may be dropped (it was never acknowledged); a complete line
/// followed by a stray byte instead of its newline is damage, not a cut.
/// O(size). Never throws on bad bytes.
[[nodiscard]] JournalRead read_journal(const Job& job, std::string_view job_sha256,
                                       std::string_view bytes);

/// A journal file, open for a Cell: one descriptor (O_APPEND) for the life of
/// the run, under an exclusive flock (a second run on the same file stops at
/// once instead of appending beside this one). Move-only; closing it releases
/// the lock.
class Journal {
  public:
    /// Opens (or creates) `path` for `job`, whose text has SHA-256 `job_sha256`.
    /// Without `resume` the file must be empty (ErrorKind::journal_exists).
    /// With `resume` it is read and checked (read_journal(); ErrorKind::journal_damaged
    /// with `PATH:LINE: why`); a torn last line is cut off the file, fsynced
    /// (torn_line() says which). O(the file's size).
    [[nodiscard]] static Expected<Journal> open(const std::string& path, const Job& job,
                                                std::string_view job_sha256, bool resume);

    [[nodiscard]] const std::string& path() const noexcept { return path_; }
    [[nodiscard]] const std::string& job_sha256() const noexcept { return sha_; }
    /// Nothing recorded (a new or empty file): the cell starts afresh and writes the header.
    [[nodiscard]] bool fresh() const noexcept { return read_.fresh; }
    /// What the file held (entries, scenario, failure bound) when it was opened.
    [[nodiscard]] const JournalRead& contents() const noexcept { return read_; }
    /// The line a resume dropped (cut by a crash before its fsync finished), or 0.
    [[nodiscard]] std::size_t torn_line() const noexcept { return read_.torn_line; }
    /// Was opened with resume.
    [[nodiscard]] bool resumed() const noexcept { return resume_; }

    /// Appends one line (payload: a JSON object's text) chained to the last one,
    /// and fsyncs. On failure errno says why, and the journal must not be written
    /// again (the line may be half there). One write(2) and one fsync(2).
    [[nodiscard]] bool append(std::string_view payload);

    Journal(Journal&& other) noexcept;
    Journal& operator=(Journal&& other) noexcept;
    Journal(const Journal&) = delete;
    Journal& operator=(const Journal&) = delete;
    ~Journal();

  private:
    Journal() = default;
    int fd_ = -1;
    bool resume_ = false;
    std::string path_, sha_;
    JournalRead read_;
    std::uint32_t last_crc_ = 0;
};

} // namespace hrcplan::runtime
