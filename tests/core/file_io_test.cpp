// Inputs are regular files only; outputs never replace what is not a regular
// file, follow links, keep permissions, and report every write error.
#include <diffeocert/src/file_io.h>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "tests/support/test_support.h"
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert {
namespace {

namespace fs = std::filesystem;
using testing::ExpectError;

struct stat Stat(const std::string& path) {
  struct stat st {};
  EXPECT_EQ(::lstat(path.c_str(), &st), 0) << path;
  return st;
}

TEST(FileIoTest, InputsMustBeRegularFiles) {
  const std::string dir = testing::TempDir();
  ExpectError([&] { ReadFileToString(dir); }, ExitCode::kNoInput, {dir, "is a directory"});
  ExpectError([] { ReadFileToString("/dev/zero"); }, ExitCode::kNoInput,
              {"/dev/zero", "not a regular file (character device)"});
  ExpectError([] { ReadSafetensors("/dev/zero"); }, ExitCode::kNoInput, {"/dev/zero", "not a regular file"});
  // A FIFO would block a plain open until a writer comes: refused at once.
  const std::string fifo = dir + "/model.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ExpectError([&] { ReadSafetensors(fifo); }, ExitCode::kNoInput, {fifo, "not a regular file (FIFO)"});
  ExpectError([&] { ReadFileToString(dir + "/missing"); }, ExitCode::kNoInput, {"missing", "no such file"});
  ExpectError([&] { CheckReadableRegularFile(fifo); }, ExitCode::kNoInput, {"FIFO"});
  fs::remove_all(dir);
}

TEST(FileIoTest, SizeLimit) {
  const std::string dir = testing::TempDir();
  std::ofstream(dir + "/f") << "0123456789";
  EXPECT_EQ(ReadFileToString(dir + "/f", 10), "0123456789");
  ExpectError([&] { ReadFileToString(dir + "/f", 9); }, ExitCode::kDataError, {"too large"});
  fs::remove_all(dir);
}

TEST(FileIoTest, ReplacesRegularFilesAtomicallyKeepingTheirMode) {
  const std::string dir = testing::TempDir();
  const std::string path = dir + "/out.json";
  WriteFileAtomically(path, "one");
  ::chmod(path.c_str(), 0640);
  WriteFileAtomically(path, "two");
  EXPECT_EQ(ReadFileToString(path), "two");
  EXPECT_EQ(Stat(path).st_mode & 07777, 0640u);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1) << "no temporary left";
  fs::remove_all(dir);
}

TEST(FileIoTest, SymbolicLinksAreFollowedNotReplaced) {
  const std::string dir = testing::TempDir();
  WriteFileAtomically(dir + "/target.json", "old");
  fs::create_symlink("target.json", dir + "/link.json");
  WriteFileAtomically(dir + "/link.json", "new");
  EXPECT_TRUE(S_ISLNK(Stat(dir + "/link.json").st_mode));
  EXPECT_EQ(ReadFileToString(dir + "/target.json"), "new");
  fs::create_symlink("nowhere.json", dir + "/dangling.json");
  ExpectError([&] { WriteFileAtomically(dir + "/dangling.json", "x"); }, ExitCode::kCantCreate,
              {"dangling.json", "dangling symbolic link"});
  fs::remove_all(dir);
}

// Before the fix, root replaced /dev/null by an empty regular file. A private
// node with /dev/null's numbers (1, 3) keeps a regression away from the real one.
TEST(FileIoTest, DeviceNodesAreWrittenThroughNotReplaced) {
  const std::string dir = testing::TempDir();
  const std::string node = dir + "/null";
  if (::mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) GTEST_SKIP() << "mknod needs root";
  WriteFileAtomically(node, "certificate");
  EXPECT_TRUE(S_ISCHR(Stat(node).st_mode));
  AppendToFile(node, "summary");
  EXPECT_TRUE(S_ISCHR(Stat(node).st_mode));
  fs::remove_all(dir);
}

TEST(FileIoTest, WriteErrorsAreReported) {
  ExpectError([] { WriteFileAtomically("/dev/full", "x"); }, ExitCode::kCantCreate,
              {"/dev/full", "No space left on device"});
  ExpectError([] { AppendToFile("/dev/full", "x"); }, ExitCode::kCantCreate, {"/dev/full"});
  EXPECT_TRUE(S_ISCHR(Stat("/dev/full").st_mode));
  const std::string dir = testing::TempDir();
  ExpectError([&] { WriteFileAtomically(dir + "/no/such/folder/c.json", "x"); }, ExitCode::kCantCreate,
              {"does not exist"});
  ExpectError([&] { WriteFileAtomically(dir, "x"); }, ExitCode::kCantCreate, {"is a directory"});
  fs::remove_all(dir);
}

TEST(FileIoTest, FifosAreWrittenThrough) {
  const std::string dir = testing::TempDir();
  const std::string fifo = dir + "/out.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] {
    std::ifstream in(fifo);
    received.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  });
  WriteFileAtomically(fifo, "through the pipe");
  reader.join();
  EXPECT_EQ(received, "through the pipe");
  EXPECT_TRUE(S_ISFIFO(Stat(fifo).st_mode));
  fs::remove_all(dir);
}

TEST(FileIoTest, AppendKeepsWhatWasThere) {
  const std::string dir = testing::TempDir();
  AppendToFile(dir + "/summary.md", "step 1\n");
  AppendToFile(dir + "/summary.md", "step 2\n");
  EXPECT_EQ(ReadFileToString(dir + "/summary.md"), "step 1\nstep 2\n");
  fs::remove_all(dir);
}

TEST(FileIoTest, IdentityFollowsLinks) {
  const std::string dir = testing::TempDir();
  WriteFileAtomically(dir + "/a", "a");
  fs::create_symlink("a", dir + "/b");
  EXPECT_EQ(IdentifyFile(dir + "/a"), IdentifyFile(dir + "/b"));
  WriteFileAtomically(dir + "/c", "c");
  EXPECT_FALSE(IdentifyFile(dir + "/a") == IdentifyFile(dir + "/c"));
  EXPECT_FALSE(IdentifyFile(dir + "/missing").has_value());
  fs::remove_all(dir);
}

long MaxRssKb() {
  struct rusage u {};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// The header is read and checked before the tensors: a 1 GiB (sparse) file
// whose header is bad costs neither time nor memory. Reading the whole file
// first, as before, raised the peak memory by 1 GiB.
TEST(FileIoTest, SafetensorsHeaderIsCheckedBeforeTheData) {
  const std::string dir = testing::TempDir();
  const std::string path = dir + "/big.safetensors";
  {
    std::string header = "{\"w\": {\"dtype\": \"F32\", \"shape\": [4], \"data_offsets\": [0, 16]}}";
    std::string bytes(8, '\0');
    for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((header.size() >> (8 * i)) & 0xff);
    std::ofstream(path, std::ios::binary) << bytes << header;
    fs::resize_file(path, uint64_t{1} << 30);  // sparse: 1 GiB of trailing zeros
  }
  const long before = MaxRssKb();
  ExpectError([&] { ReadSafetensors(path); }, ExitCode::kDataError, {"trailing bytes"});
  EXPECT_LT(MaxRssKb() - before, 64 * 1024) << "peak memory grew by more than 64 MB";
  // A header length beyond the limit is refused from the first 8 bytes.
  {
    std::string bytes(8, '\0');
    const uint64_t n = uint64_t{200} << 20;
    for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((n >> (8 * i)) & 0xff);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes << "{";
    fs::resize_file(path, n + 8);
  }
  ExpectError([&] { ReadSafetensors(path); }, ExitCode::kDataError, {"header too large"});
  EXPECT_LT(MaxRssKb() - before, 64 * 1024);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace diffeocert
