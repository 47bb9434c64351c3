#include <diffeocert/src/file_io.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

#include <diffeocert/src/error.h>

namespace diffeocert {

namespace {

std::string Errno(int e) { return std::strerror(e); }

// What a non-regular file is, for messages.
const char* KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "directory";
  if (S_ISFIFO(mode)) return "FIFO";
  if (S_ISCHR(mode)) return "character device";
  if (S_ISBLK(mode)) return "block device";
  if (S_ISSOCK(mode)) return "socket";
  if (S_ISLNK(mode)) return "symbolic link";
  return "special file";
}

[[noreturn]] void ThrowNotRegular(const std::string& path, mode_t mode) {
  if (S_ISDIR(mode)) ThrowNoInput(path + ": is a directory, not a file");
  ThrowNoInput(path + ": not a regular file (" + KindOf(mode) + "); give a file");
}

[[noreturn]] void ThrowOpenFailed(const std::string& path, int e) {
  if (e == ENOENT || e == ENOTDIR) ThrowNoInput(path + ": no such file");
  if (e == EACCES || e == EPERM) ThrowNoInput(path + ": permission denied");
  ThrowNoInput(path + ": cannot open (" + Errno(e) + ")");
}

// Writes all of `data` to `fd`; returns 0 or the errno of the failure.
int WriteAll(int fd, const std::string& data) {
  const char* p = data.data();
  size_t left = data.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;
    p += n;
    left -= static_cast<size_t>(n);
  }
  return 0;
}

std::string FolderOf(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

// Temporary file beside `target`, then rename over it: readers never see a
// half-written file, and a failed run leaves the old one in place.
void ReplaceAtomically(const std::string& target, const std::string& contents, mode_t mode,
                       const struct stat* existing) {
  const std::string folder = FolderOf(target);
  std::string tmp = folder + "/." + std::filesystem::path(target).filename().string() + ".tmp.XXXXXX";
  const int fd = ::mkostemp(tmp.data(), O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT || e == ENOTDIR)
      ThrowOutputError(target + ": cannot write file (folder " + folder + " does not exist)");
    ThrowOutputError(target + ": cannot write file in folder " + folder + " (" + Errno(e) + ")");
  }
  auto fail = [&](const std::string& what, int e) {
    ::close(fd);
    ::unlink(tmp.c_str());
    ThrowOutputError(target + ": " + what + " (" + Errno(e) + ")");
  };
  if (::fchmod(fd, mode) != 0) fail("cannot set permissions", errno);
  // Root replacing someone else's file keeps its owner (best effort).
  if (existing && ::geteuid() == 0) (void)!::fchown(fd, existing->st_uid, existing->st_gid);
  if (const int e = WriteAll(fd, contents)) fail("write failed", e);
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    ThrowOutputError(target + ": write failed (" + Errno(e) + ")");
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    ThrowOutputError(target + ": cannot rename the temporary file over it (" + Errno(e) + ")");
  }
}

// An existing character device or FIFO: open it as it is and write.
void WriteThrough(const std::string& path, const std::string& contents, int flags) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY | flags);
  if (fd < 0) ThrowOutputError(path + ": cannot open for writing (" + Errno(errno) + ")");
  const int e = WriteAll(fd, contents);
  const int c = ::close(fd) != 0 ? errno : 0;
  if (e || c) ThrowOutputError(path + ": write failed (" + Errno(e ? e : c) + ")");
}

// Only character devices (/dev/null, a terminal) and FIFOs take writes
// through; a block device or socket is never a report's destination.
void CheckWritableSpecial(const std::string& path, mode_t mode) {
  if (S_ISDIR(mode)) ThrowOutputError(path + ": is a directory, not a file");
  if (!S_ISCHR(mode) && !S_ISFIFO(mode))
    ThrowOutputError(path + ": is a " + KindOf(mode) + "; refusing to write a report over it");
}

int StandardStream(const std::string& path) {
  if (path == "/dev/stdout") return 1;
  if (path == "/dev/stderr") return 2;
  return -1;
}

}  // namespace

InputFile::InputFile(const std::string& path) : path_(path) {
  // stat first: opening a tape or a terminal can have effects of its own.
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) ThrowOpenFailed(path, errno);
  if (!S_ISREG(st.st_mode)) ThrowNotRegular(path, st.st_mode);
  // O_NONBLOCK: if the path was swapped for a FIFO since, open must not block.
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd_ < 0) ThrowOpenFailed(path, errno);
  if (::fstat(fd_, &st) != 0) {
    const int e = errno;
    ::close(fd_);
    ThrowNoInput(path + ": cannot read (" + Errno(e) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd_);
    ThrowNotRegular(path, st.st_mode);
  }
  size_ = static_cast<uint64_t>(st.st_size);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::string InputFile::Read(uint64_t offset, uint64_t count) const {
  std::string out(count, '\0');
  uint64_t done = 0;
  while (done < count) {
    const ssize_t n = ::pread(fd_, out.data() + done, count - done, static_cast<off_t>(offset + done));
    if (n < 0) {
      if (errno == EINTR) continue;
      ThrowNoInput(path_ + ": read error (" + Errno(errno) + ")");
    }
    if (n == 0)
      ThrowDataError(path_ + ": truncated file (needs " + std::to_string(offset + count) + " bytes, has " +
                     std::to_string(offset + done) + ")");
    done += static_cast<uint64_t>(n);
  }
  return out;
}

void CheckReadableRegularFile(const std::string& path) { InputFile probe(path); }

std::string ReadFileToString(const std::string& path, uint64_t max_bytes) {
  const InputFile in(path);
  if (in.size() > max_bytes)
    ThrowDataError(path + ": file too large (" + std::to_string(in.size()) + " bytes, limit " +
                   std::to_string(max_bytes) + ")");
  return in.Read(0, in.size());
}

std::string ReadStdin(uint64_t max_bytes) {
  std::string out;
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(0, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      ThrowNoInput("<stdin>: read error (" + Errno(errno) + ")");
    }
    if (n == 0) break;
    out.append(buffer, static_cast<size_t>(n));
    if (out.size() > max_bytes)
      ThrowDataError("<stdin>: input too large (limit " + std::to_string(max_bytes) + " bytes)");
  }
  return out;
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  if (path.empty()) ThrowOutputError("empty output path");
  if (const int fd = StandardStream(path); fd >= 0) {
    std::cout.flush();
    if (const int e = WriteAll(fd, contents)) ThrowOutputError(path + ": write failed (" + Errno(e) + ")");
    return;
  }
  struct stat link;
  if (::lstat(path.c_str(), &link) != 0) {
    if (errno != ENOENT) ThrowOutputError(path + ": cannot write file (" + Errno(errno) + ")");
    const mode_t mask = ::umask(0);
    ::umask(mask);
    ReplaceAtomically(path, contents, 0666 & ~mask, nullptr);
    return;
  }
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) ThrowOutputError(path + ": is a dangling symbolic link");
  if (!S_ISREG(st.st_mode)) {
    CheckWritableSpecial(path, st.st_mode);
    WriteThrough(path, contents, 0);
    return;
  }
  // A regular file, perhaps behind symbolic links: replace the file the
  // links point to, not the links.
  std::string target = path;
  if (S_ISLNK(link.st_mode)) {
    std::error_code ec;
    target = std::filesystem::canonical(path, ec).string();
    if (ec) ThrowOutputError(path + ": cannot resolve the symbolic link (" + ec.message() + ")");
  }
  ReplaceAtomically(target, contents, st.st_mode & 07777, &st);
}

void AppendToFile(const std::string& path, const std::string& contents) {
  if (path.empty()) ThrowOutputError("empty output path");
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) CheckWritableSpecial(path, st.st_mode);
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC | O_NOCTTY, 0666);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT) ThrowOutputError(path + ": cannot write file (folder " + FolderOf(path) + " does not exist)");
    ThrowOutputError(path + ": cannot open for appending (" + Errno(e) + ")");
  }
  const int e = WriteAll(fd, contents);
  const int c = ::close(fd) != 0 ? errno : 0;
  if (e || c) ThrowOutputError(path + ": write failed (" + Errno(e ? e : c) + ")");
}

void WriteStdout(const std::string& contents) {
  std::cout << contents << std::flush;
  if (!std::cout) ThrowOutputError("standard output: write failed");
}

std::optional<FileIdentity> IdentifyFile(const std::string& path) {
  struct stat st;
  if (path.empty() || ::stat(path.c_str(), &st) != 0) return std::nullopt;
  return FileIdentity{static_cast<uint64_t>(st.st_dev), static_cast<uint64_t>(st.st_ino)};
}

bool IsSameFile(const std::string& a, const std::string& b) {
  if (a.empty() || b.empty()) return false;
  const std::optional<FileIdentity> ia = IdentifyFile(a), ib = IdentifyFile(b);
  if (ia || ib) return ia == ib;
  std::error_code ea, eb;
  const std::filesystem::path ca = std::filesystem::weakly_canonical(std::filesystem::absolute(a), ea);
  const std::filesystem::path cb = std::filesystem::weakly_canonical(std::filesystem::absolute(b), eb);
  return !ea && !eb && ca == cb;
}

}  // namespace diffeocert
