// The CLI's allocator settings (src/process_setup.h), checked against what
// the kernel reports for this process's mappings.
#include <diffeocert/src/process_setup.h>

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

namespace diffeocert {
namespace {

std::string FirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

// The "THPeligible:" field of the mapping that holds `address` (-1: no such mapping).
int HugePageEligible(const void* address) {
  const auto a = reinterpret_cast<uintptr_t>(address);
  std::ifstream smaps("/proc/self/smaps");
  std::string line;
  bool inside = false;
  while (std::getline(smaps, line)) {
    unsigned long long lo = 0, hi = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> lo >> dash >> hi && dash == '-' && line.find(':') > line.find(' ')) {
      inside = lo <= a && a < hi;
      continue;
    }
    if (inside && line.rfind("THPeligible:", 0) == 0) return std::stoi(line.substr(12));
  }
  return -1;
}

long MinorFaults() {
  rusage r{};
  getrusage(RUSAGE_SELF, &r);
  return r.ru_minflt;
}

// A counter of /proc/vmstat (-1 if absent).
long VmStat(const std::string& name) {
  std::ifstream in("/proc/vmstat");
  std::string key;
  long value = 0;
  while (in >> key >> value)
    if (key == name) return value;
  return -1;
}

// The CLI calls TuneAllocatorForBatchWork first thing, before any TBB work;
// a test binary has run other tests (and started TBB's workers, with their
// arenas) by now. So the checks run in a fresh process of this binary, as
// the CLI would: only this test, marked by the environment.
TEST(ProcessSetupTest, HeapsOfTheMainThreadAndOfWorkersMayUseHugePages) {
  constexpr const char* kChild = "DIFFEOCERT_PROCESS_SETUP_TEST_CHILD";
  if (!std::getenv(kChild)) {
    const std::string cmd = std::string(kChild) + "=1 /proc/" + std::to_string(getpid()) +
                            "/exe --gtest_filter=ProcessSetupTest.HeapsOfTheMainThreadAndOfWorkersMayUseHugePages";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return;
  }
  const std::string mode = FirstLine("/sys/kernel/mm/transparent_hugepage/enabled");
  if (mode.empty() || mode.find("[never]") != std::string::npos) GTEST_SKIP() << "transparent huge pages are off here";
  if (!TuneAllocatorForBatchWork()) GTEST_SKIP() << "no advice under AddressSanitizer or DIFFEOCERT_NO_THP";
  const long fallbacks = VmStat("thp_fault_fallback");
  const long before_main = MinorFaults();
  const std::vector<char> main_block(8 << 20, 1);  // from the main heap (below the mmap threshold)
  const long main_faults = MinorFaults() - before_main;
  // Its middle: the advised range starts past the pages touched before the advice.
  EXPECT_EQ(HugePageEligible(main_block.data() + main_block.size() / 2), 1);
  // Blocks the workers allocate come from their own arenas, advised as each worker starts.
  std::mutex m;
  std::vector<std::unique_ptr<std::vector<char>>> worker_blocks;
  const long before_workers = MinorFaults();
  tbb::parallel_for(0, 16, [&](int) {
    auto block = std::make_unique<std::vector<char>>(4 << 20, 1);
    std::lock_guard<std::mutex> lock(m);
    worker_blocks.push_back(std::move(block));
  });
  const long worker_faults = MinorFaults() - before_workers;
  for (const auto& b : worker_blocks) EXPECT_EQ(HugePageEligible(b->data() + b->size() / 2), 1);
  // And the pages really are 2 MB ones from the first block on: 8 MB in 4 KB
  // pages are 2,048 faults, 72 MB 18,432; in 2 MB pages 4 and 36 (a few more
  // for the blocks' edges and the workers' own start). Not when the kernel
  // had no free 2 MB page to give (it falls back and counts it).
  if (fallbacks >= 0 && VmStat("thp_fault_fallback") > fallbacks) GTEST_SKIP() << "the kernel fell back to 4 KB pages";
  EXPECT_LT(main_faults, 64);
  EXPECT_LT(worker_faults, 256);
}

}  // namespace
}  // namespace diffeocert
