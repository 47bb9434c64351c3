// Reading inputs and writing outputs without surprises.
//
// Inputs: only regular files are read (a FIFO would block, /dev/zero would
// never end), and never more than a stated number of bytes. Outputs: a
// regular file (or a new path) is replaced atomically (temporary file in the
// same folder, then rename), keeping its permissions; an existing path that
// is not a regular file (/dev/null, /dev/stdout, a FIFO, a terminal) is
// written through, never replaced; a symbolic link is followed and its target
// updated. Every write error (a full disk, /dev/full) is reported.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace diffeocert {

// Generous defaults: the largest model in use is a few MB.
inline constexpr uint64_t kMaxInputFileBytes = uint64_t{4} << 30;  // 4 GiB
inline constexpr uint64_t kMaxStdinBytes = uint64_t{1} << 30;      // 1 GiB

// An open regular file. Throws Error(kNoInput) "<path>: no such file",
// "<path>: is a directory", "<path>: not a regular file (FIFO)" etc.
class InputFile {
 public:
  explicit InputFile(const std::string& path);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::string& path() const { return path_; }
  uint64_t size() const { return size_; }  // at open time
  // Reads bytes [offset, offset + count); throws Error(kDataError)
  // "<path>: truncated (...)" if the file ends first, Error(kNoInput) on a read error.
  std::string Read(uint64_t offset, uint64_t count) const;

 private:
  std::string path_;
  int fd_ = -1;
  uint64_t size_ = 0;
};

// Throws like InputFile's constructor; for readers that open files themselves (libmatio).
void CheckReadableRegularFile(const std::string& path);

// Reads a whole regular file; Error(kDataError) "<path>: file too large" above `max_bytes`.
std::string ReadFileToString(const std::string& path, uint64_t max_bytes = kMaxInputFileBytes);
// Reads standard input to its end (at most `max_bytes`, else Error(kDataError)).
std::string ReadStdin(uint64_t max_bytes = kMaxStdinBytes);

// Writes `contents` to `path` as described above. Error(kCantCreate) names
// the path: the folder does not exist or is not writable, the path is a
// directory or a dangling link, or a write failed (ENOSPC...).
void WriteFileAtomically(const std::string& path, const std::string& contents);
// Appends `contents` with one O_APPEND write (creates the file if missing),
// e.g. to $GITHUB_STEP_SUMMARY, which earlier steps also write.
void AppendToFile(const std::string& path, const std::string& contents);
// Writes to standard output; Error(kCantCreate) if that fails (`> /dev/full`).
void WriteStdout(const std::string& contents);

// Identity of an existing file (symbolic links followed), to tell whether two
// paths are the same file; empty if the path does not exist.
struct FileIdentity {
  uint64_t device = 0, inode = 0;
  bool operator==(const FileIdentity& o) const { return device == o.device && inode == o.inode; }
};
std::optional<FileIdentity> IdentifyFile(const std::string& path);
// True if the two paths name one file: the same existing file (hard links,
// symbolic links and spellings such as ./a or a/../a included), or, when
// neither exists yet, the same path once the existing folders' links are
// resolved (two outputs of one run that would collide).
bool IsSameFile(const std::string& a, const std::string& b);

}  // namespace diffeocert
