// The CLI's allocator settings (src/process_setup.h), checked against what
// the kernel reports for this process's mappings.
#include "src/process_setup.h"

#include <gtest/gtest.h>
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
  const std::vector<char> main_block(8 << 20, 1);  // from the main heap (below the mmap threshold)
  // Its middle: the advised range starts at the first 2 MB boundary of the heap's free top.
  EXPECT_EQ(HugePageEligible(main_block.data() + main_block.size() / 2), 1);
  // Blocks the workers allocate come from their own arenas, advised as each worker starts.
  std::mutex m;
  std::vector<std::unique_ptr<std::vector<char>>> worker_blocks;
  tbb::parallel_for(0, 16, [&](int) {
    auto block = std::make_unique<std::vector<char>>(4 << 20, 1);
    std::lock_guard<std::mutex> lock(m);
    worker_blocks.push_back(std::move(block));
  });
  for (const auto& b : worker_blocks) EXPECT_EQ(HugePageEligible(b->data() + b->size() / 2), 1);
}

}  // namespace
}  // namespace diffeocert
