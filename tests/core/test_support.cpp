#include "tests/core/test_support.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "diffeocert/version.h"
#include "src/safetensors.h"

namespace diffeocert::testing {

std::string SharedDir() {
  if (const char* env = std::getenv("DIFFEOCERT_SHARED_DIR")) return env;
  return DIFFEOCERT_SHARED_DIR;
}

std::string TestVector(const std::string& name) { return SharedDir() + "/testvectors/" + name; }

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(ReadFileToString(path)); }

PointBatch JsonPoints(const nlohmann::json& list) {
  PointBatch p(2, static_cast<Eigen::Index>(list.size()));
  for (size_t i = 0; i < list.size(); ++i) {
    p(0, static_cast<Eigen::Index>(i)) = list[i][0].get<double>();
    p(1, static_cast<Eigen::Index>(i)) = list[i][1].get<double>();
  }
  return p;
}

std::string TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string("diffeocert_") + (info ? info->test_suite_name() : "x") + "_" +
                     (info ? info->name() : "y") + "_" + std::to_string(::getpid());
  for (char& c : name)
    if (c == '/') c = '_';
  auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace diffeocert::testing
