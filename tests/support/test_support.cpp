#include "tests/support/test_support.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include <diffeocert/src/file_io.h>
#include <diffeocert/version.h>

namespace diffeocert::testing {

std::string SharedDir() {
  if (const char* env = std::getenv("DIFFEOCERT_SHARED_DIR")) return env;
  return DIFFEOCERT_SHARED_DIR;
}

std::string TestVector(const std::string& name) { return SharedDir() + "/testvectors/" + name; }

std::string SourceDir() { return DIFFEOCERT_TEST_SOURCE_DIR; }

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(ReadFileToString(path)); }

nlohmann::json WithoutTimings(nlohmann::json j) {
  if (j.is_object()) {
    j.erase("seconds");
    j.erase("created_utc");
    for (auto& [key, value] : j.items()) value = WithoutTimings(value);
  } else if (j.is_array()) {
    for (auto& value : j) value = WithoutTimings(value);
  }
  return j;
}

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

std::string ExpectError(const std::function<void()>& f, ExitCode code, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no diffeocert::Error was thrown";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(static_cast<int>(e.code()), static_cast<int>(code)) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "not one line: " << message;
    for (const std::string& part : parts)
      EXPECT_NE(message.find(part), std::string::npos) << "message: " << message << "\nlacks:   " << part;
    return message;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected diffeocert::Error, got " << e.what();
  }
  return "";
}

}  // namespace diffeocert::testing
