// The journal (hrcplan/runtime/journal.hpp): its checksummed lines, the reader
// a resume trusts only after every check, and the file a Cell appends to.
#include <hrcplan/runtime/digest.hpp>
#include <hrcplan/runtime/journal.hpp>
#include <hrcplan/runtime/json.hpp>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <limits>
#include <set>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utility>

namespace hrcplan::runtime {

namespace {

constexpr std::string_view crc_key = ",\"crc\":\"";
constexpr std::size_t crc_suffix = crc_key.size() + 8 + 2; // ,"crc":"XXXXXXXX"}

std::uint32_t chained(std::string_view payload, std::uint32_t previous) {
    std::string text = previous ? hex32(previous) : std::string();
    text += payload;
    return crc32c(text);
}

// The payload of a checksummed line whose chain starts at `previous`, or why not.
std::optional<std::string> verify_line(std::string_view line, std::uint32_t previous,
                                       std::uint32_t& crc, std::string& why) {
    if (line.size() < crc_suffix + 2 || line.front() != '{' ||
        line.substr(line.size() - 2) != "\"}" ||
        line.substr(line.size() - crc_suffix, crc_key.size()) != crc_key) {
        why =
            "no checksum: the line does not end in ,\"crc\":\"XXXXXXXX\"} (the journal is damaged)";
        return std::nullopt;
    }
    std::string payload(line.substr(0, line.size() - crc_suffix));
    payload += '}';
    std::string_view written = line.substr(line.size() - 10, 8);
    crc = chained(payload, previous);
    if (hex32(crc) != written) {
        why = "checksum mismatch (the line says " + std::string(written) + ", its text gives " +
              hex32(crc) + "): the journal is damaged";
        return std::nullopt;
    }
    return payload;
}

} // namespace

std::string journal_line(std::string_view payload, std::uint32_t previous, std::uint32_t& crc) {
    crc = chained(payload, previous);
    std::string line(payload.substr(0, payload.size() - 1)); // without its closing }
    line += crc_key;
    line += hex32(crc);
    line += "\"}";
    return line;
}

JournalRead read_journal(const Job& job, std::string_view job_sha256, std::string_view bytes) {
    JournalRead r;
    r.keep = bytes.size();
    auto fail = [&](std::size_t line, std::string why) {
        r.error = std::move(why);
        r.error_line = line;
        return r;
    };
    // the torn tail: what follows the last newline
    std::size_t complete = bytes.rfind('\n');
    complete = complete == std::string_view::npos ? 0 : complete + 1;
    std::string_view tail = bytes.substr(complete);
    std::uint32_t crc = 0;
    std::size_t at = 0, number = 0;
    bool header = false;
    std::set<std::string> ids;
    while (at < complete) {
        std::size_t nl = bytes.find('\n', at);
        std::string_view line = bytes.substr(at, nl - at);
        at = nl + 1;
        ++number;
        std::string why;
        std::uint32_t next = 0;
        auto payload = verify_line(line, crc, next, why);
        if (!payload && number == 1) {
            auto old = parse_json(line);
            if (old.is_object() && old.contains("job") && !old.contains("journal"))
                return fail(
                    number,
                    "no format version: a journal of an earlier hrcplan, without checksums (this "
                    "one reads format " +
                        std::to_string(journal_format) + ")");
        }
        if (!payload)
            return fail(number, why);
        crc = next;
        std::string invalid;
        auto j = parse_json(*payload, &invalid);
        if (j.is_discarded())
            return fail(number, invalid == "not JSON" ? "not a JSON object"
                                                      : "not a JSON object: " + invalid);
        if (!j.is_object())
            return fail(number, "not a JSON object");
        if (!header) {
            if (!j.contains("journal"))
                return fail(number, "no format version: not a journal of this hrcplan (format " +
                                        std::to_string(journal_format) + ")");
            if (!j["journal"].is_number_integer() || j["journal"] != journal_format)
                return fail(number, "journal format " + shown_json(j["journal"]) +
                                        ", but this hrcplan reads format " +
                                        std::to_string(journal_format));
            for (const auto& [k, v] : j.items())
                if (k != "journal" && k != "job" && k != "job_sha256" && k != "scenario" &&
                    k != "max_failures")
                    return fail(number, "unknown field \"" + k + "\" in the header");
            if (!j.contains("job") || !j["job"].is_string())
                return fail(number, "the header has no \"job\" name");
            if (j["job"].get<std::string>() != job.name())
                return fail(number, "not a journal of job " + std::string(job.name()) +
                                        " (it is of job " + shown_json(j["job"]) + ")");
            if (!j.contains("job_sha256") || !j["job_sha256"].is_string())
                return fail(number, "the header has no \"job_sha256\"");
            if (j["job_sha256"].get<std::string>() != job_sha256)
                return fail(number, "the journal was written for another text of job " +
                                        std::string(job.name()) + " (SHA-256 " +
                                        j["job_sha256"].get<std::string>() +
                                        "; the job file's is " + std::string(job_sha256) +
                                        "): the job file changed since");
            if (!j.contains("max_failures") || !j["max_failures"].is_number_integer() ||
                j["max_failures"].get<std::int64_t>() < 0 ||
                (j["max_failures"].is_number_unsigned() &&
                 j["max_failures"].get<std::uint64_t>() >
                     static_cast<std::uint64_t>(std::numeric_limits<int>::max())) ||
                j["max_failures"].get<std::int64_t>() > std::numeric_limits<int>::max())
                return fail(number, "\"max_failures\" must be an integer from 0 to " +
                                        std::to_string(std::numeric_limits<int>::max()) + ", not " +
                                        (j.contains("max_failures") ? shown_json(j["max_failures"])
                                                                    : "missing"));
            r.max_failures = static_cast<int>(j["max_failures"].get<std::int64_t>());
            if (!j.contains("scenario") || !j["scenario"].is_object())
                return fail(number, "the header has no \"scenario\" object");
            const auto& sj = j["scenario"];
            for (const auto& [k, v] : sj.items())
                if (k != "present" && k != "levels")
                    return fail(number, "unknown field \"" + k + "\" in the header's scenario");
            auto s = scenario_from_json(job, sj.value("present", nlohmann::json()),
                                        sj.value("levels", nlohmann::json()), true);
            if (!s.ok())
                return fail(number, "the header's scenario: " + s.error().message);
            r.scenario = s.value();
            header = true;
            continue;
        }
        auto e = parse_event(j);
        if (!e.ok())
            return fail(number, e.error().message);
        JournalEntry entry{e.value(), std::nullopt, number};
        if (j.contains("id")) {
            if (!ids.insert(j["id"].dump()).second)
                return fail(number, "the id " + shown_json(j["id"]) + " is in the journal twice");
            entry.id = event_id(j);
        }
        r.entries.push_back(std::move(entry));
    }
    if (!tail.empty()) {
        // a complete line with a stray byte where its newline was is damage, not a cut
        std::uint32_t ignored = 0;
        std::string why;
        if (tail.size() > 1 && verify_line(tail.substr(0, tail.size() - 1), crc, ignored, why))
            return fail(number + 1,
                        "a stray byte instead of the line's newline: the journal is damaged");
        // a cut can only leave the start of a line hrcplan wrote, a JSON object's:
        // anything else (a one-line job file, notes without a newline) is not a
        // journal, and dropping it would destroy the file
        // after a crash a filesystem can leave the file's new length with zeros
        // where the unwritten (never acknowledged) line was: zeros after complete
        // lines are such a tail (a file of zeros alone is no journal)
        const bool zeros = complete > 0 && tail.find_first_not_of('\0') == std::string_view::npos;
        if (!zeros && tail.rfind("{\"", 0) != 0 && tail != "{")
            return fail(number + 1, "the last line, without its newline, does not begin as a "
                                    "journal line does: this is not a journal (or it is damaged)");
        r.keep = complete;
        r.torn_line = number + 1;
    }
    r.fresh = !header;
    r.last_crc = crc;
    return r;
}

bool write_fully(int fd, std::string_view text) {
    const char* p = text.data();
    std::size_t left = text.size();
    while (left) {
        ssize_t n = ::write(fd, p, left);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0) {
            if (n == 0)
                errno = EIO;
            return false;
        }
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    return true;
}

namespace {

bool write_all(int fd, std::string_view text) {
    return write_fully(fd, text) && ::fsync(fd) == 0;
}

Error io_error(ErrorKind kind, std::string message) {
    return Error{kind, std::move(message)};
}

} // namespace

Expected<Journal> Journal::open(const std::string& path, const Job& job,
                                std::string_view job_sha256, bool resume) {
    Journal j;
    j.path_ = path;
    j.sha_ = std::string(job_sha256);
    j.resume_ = resume;
    j.read_.fresh = true;
    // one descriptor for the life of the run, locked: a second run on the same
    // journal stops at once instead of appending beside this one
    struct stat before {};
    const bool existed = ::stat(path.c_str(), &before) == 0;
    j.fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (j.fd_ < 0)
        return io_error(ErrorKind::journal_io, "cannot open " + path + ": " + std::strerror(errno));
    struct stat st {};
    if (::fstat(j.fd_, &st) != 0 || !S_ISREG(st.st_mode))
        return io_error(ErrorKind::journal_io,
                        path + " is not a regular file: a journal must be one");
    // a journal without any write permission is one its owner keeps as it is (root,
    // who could open it anyway, too), as for every file hrcplan writes
    if (existed && (st.st_mode & 0222) == 0)
        return io_error(ErrorKind::journal_io,
                        "cannot open " + path + ": " + std::strerror(EACCES) +
                            " (no one may write it: make it writable to go on)");
    // `--journal /dev/stdout > out.txt`: the outputs would be written between the
    // journal's lines, and the journal lost at the next resume
    for (int standard : {0, 1, 2}) {
        struct stat other {};
        if (::fstat(standard, &other) == 0 && other.st_dev == st.st_dev &&
            other.st_ino == st.st_ino)
            return io_error(ErrorKind::journal_io, path + " is the file of standard " +
                                                       (standard == 0   ? "input"
                                                        : standard == 1 ? "output"
                                                                        : "error") +
                                                       ": a journal must be a file of its own");
    }
    if (::flock(j.fd_, LOCK_EX | LOCK_NB) != 0) {
        if (errno == EWOULDBLOCK)
            return io_error(ErrorKind::journal_in_use,
                            path + " is in use by another hrcplan run (it is locked)");
        return io_error(ErrorKind::journal_io, "cannot lock " + path + ": " + std::strerror(errno));
    }
    std::string bytes;
    for (;;) {
        char buf[1 << 16];
        ssize_t n = ::pread(j.fd_, buf, sizeof buf, static_cast<off_t>(bytes.size()));
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0)
            return io_error(ErrorKind::journal_io,
                            "cannot read " + path + ": " + std::strerror(errno));
        if (n == 0)
            break;
        bytes.append(buf, static_cast<std::size_t>(n));
    }
    if (!resume && !bytes.empty())
        return io_error(ErrorKind::journal_exists,
                        path + " exists and is not empty: resume to go on from it");
    if (!resume)
        return j;
    j.read_ = read_journal(job, job_sha256, bytes);
    if (!j.read_.error.empty())
        return io_error(ErrorKind::journal_damaged,
                        path + ":" + std::to_string(j.read_.error_line) + ": " + j.read_.error);
    if (j.read_.keep < bytes.size()) {
        // a last line without its newline was cut by a crash before its fsync
        // finished: it was never acknowledged, so it is dropped
        if (::ftruncate(j.fd_, static_cast<off_t>(j.read_.keep)) != 0 || ::fsync(j.fd_) != 0)
            return io_error(ErrorKind::journal_io, "cannot cut the torn last line of " + path +
                                                       ": " + std::strerror(errno));
    }
    j.last_crc_ = j.read_.fresh ? 0 : j.read_.last_crc;
    return j;
}

bool Journal::append(std::string_view payload) {
    if (fd_ < 0) {
        errno = EBADF;
        return false;
    }
    std::uint32_t crc = 0;
    std::string line = journal_line(payload, last_crc_, crc);
    line += '\n';
    if (!write_all(fd_, line)) {
        // the line may be half there: nothing more is appended after it
        int why = errno;
        ::close(fd_);
        fd_ = -1;
        errno = why;
        return false;
    }
    last_crc_ = crc;
    return true;
}

Journal::Journal(Journal&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), resume_(other.resume_), path_(std::move(other.path_)),
      sha_(std::move(other.sha_)), read_(std::move(other.read_)), last_crc_(other.last_crc_) {}

Journal& Journal::operator=(Journal&& other) noexcept {
    if (this != &other) {
        if (fd_ >= 0)
            ::close(fd_);
        fd_ = std::exchange(other.fd_, -1);
        resume_ = other.resume_;
        path_ = std::move(other.path_);
        sha_ = std::move(other.sha_);
        read_ = std::move(other.read_);
        last_crc_ = other.last_crc_;
    }
    return *this;
}

Journal::~Journal() {
    if (fd_ >= 0)
        ::close(fd_);
}

} // namespace hrcplan::runtime
