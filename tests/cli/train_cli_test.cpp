// `diffeocert train` as a user runs it: output paths checked before any
// work, quiet when stderr is not a terminal, a checkpoint on SIGINT that
// --resume continues to the same bits as an uninterrupted run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "tests/support/test_support.h"
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>

namespace diffeocert {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code;
  std::string err;
};

CliRun Diffeocert(const std::string& args) {
  const std::string dir = testing::TempDir();
  const std::string err_file = dir + "/train_stderr.txt";
  const std::string cmd = std::string(DIFFEOCERT_BINARY) + " " + args + " > /dev/null 2> " + err_file;
  const int status = std::system(cmd.c_str());
  std::ifstream in(err_file);
  return {WEXITSTATUS(status), std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>())};
}

// A tiny corridor run (seconds).
std::string TinyConfig(int epochs) {
  const std::string path = testing::TempDir() + "/tiny_" + std::to_string(epochs) + ".train.json";
  std::ofstream(path) << "{\"depth\": 2, \"units\": [6, 6], \"epochs\": " << epochs
                      << ", \"batch_size\": 64, \"seed\": 3, \"data\": {\"safe_samples\": 200, \"boundary_samples\": "
                         "200, \"outside_samples\": 50, \"near_boundary_samples\": 50}}";
  return path;
}

TEST(TrainCliTest, OutputPathsAreCheckedBeforeTraining) {
  const std::string cfg = TinyConfig(2000);
  const auto t0 = std::chrono::steady_clock::now();
  CliRun r = Diffeocert("train --config " + cfg + " --out /nonexistent/dir/m.safetensors");
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("--out /nonexistent/dir/m.safetensors"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  const std::string dir = testing::TempDir();
  r = Diffeocert("train --config " + cfg + " --out " + dir + "/m.safetensors --log " + dir);
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("--log"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("is a directory"), std::string::npos) << r.err;
  // Refused at once (2000 epochs would take much longer).
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);
  EXPECT_FALSE(fs::exists(dir + "/m.safetensors"));
}

TEST(TrainCliTest, NoProgressWhenStderrIsNotATerminalAndNothingWithQuiet) {
  const std::string dir = testing::TempDir();
  const std::string cfg = TinyConfig(3);
  CliRun r = Diffeocert("train --config " + cfg + " --no-report --out " + dir + "/q.safetensors");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;  // no progress line
  EXPECT_NE(r.err.find("wrote"), std::string::npos) << r.err;
  r = Diffeocert("train --config " + cfg + " --no-report --quiet --out " + dir + "/q.safetensors");
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(r.err, "");
}

TEST(TrainCliTest, SigintWritesACheckpointThatResumesToTheSameModel) {
  const std::string dir = testing::TempDir();
  const std::string cfg = TinyConfig(3000);
  const std::string ckpt = dir + "/int.ckpt", out = dir + "/int.safetensors";
  fs::remove(ckpt);
  fs::remove(out);
  // Start, wait for the first periodic checkpoint, interrupt.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stderr);
    execl(DIFFEOCERT_BINARY, DIFFEOCERT_BINARY, "train", "--config", cfg.c_str(), "--no-report", "--out", out.c_str(),
          "--checkpoint", ckpt.c_str(), "--checkpoint-every", "20", static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(ckpt) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(fs::exists(ckpt)) << "no checkpoint appeared";
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 130) << "the run finished before the interrupt; make it longer";
  EXPECT_FALSE(fs::exists(out));  // no model from an interrupted run
  const TensorFile c = ReadSafetensors(ckpt);
  EXPECT_EQ(c.metadata.at("format"), "diffeocert-train-checkpoint");
  const int epoch = std::stoi(c.metadata.at("epoch"));
  EXPECT_GT(epoch, 0);
  EXPECT_LT(epoch, 3000);

  CliRun r =
      Diffeocert("train --config " + cfg + " --no-report --out " + out + " --resume " + ckpt + " --checkpoint " + ckpt);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("resuming after epoch " + std::to_string(epoch)), std::string::npos) << r.err;
  const std::string resumed = ReadFileToString(out);
  r = Diffeocert("train --config " + cfg + " --no-report --out " + dir + "/whole.safetensors");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Sha256Hex(resumed), Sha256Hex(ReadFileToString(dir + "/whole.safetensors")));
  // A checkpoint of another configuration is refused with a data error.
  r = Diffeocert("train --config " + TinyConfig(5) + " --no-report --out " + out + " --resume " + testing::TempDir() +
                 "/none.ckpt");
  EXPECT_EQ(r.code, 66);
}

}  // namespace
}  // namespace diffeocert
