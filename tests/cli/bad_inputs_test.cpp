// Bad input, run as a user runs it: every case is a whole `diffeocert`
// process with default flags, and gets its documented exit code and a
// one-line "diffeocert: ..." message naming what is wrong, or a verdict, never
// a crash, a hang or exit 70. The table of docs/bad-inputs.md is this file.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>

#include "tests/cli/cli_run.h"
#include <diffeocert/src/bilipnet_params.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>

namespace diffeocert {
namespace {

namespace fs = std::filesystem;
using testing::CliRun;
using testing::Diffeocert;
using testing::Lines;

const std::string kSmall = testing::TestVector("tv_small.safetensors");

// Model files the format allows but that used to end in exit 70, and ones it forbids.
class BadInputs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(fs::temp_directory_path() / ("diffeocert_bad_inputs_" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    const TensorFile base = ReadSafetensors(kSmall);
    auto save = [](const std::string& name, const TensorFile& f, const char* dtype = "F32") {
      WriteSafetensors(Path(name), f, dtype);
    };
    TensorFile f64 = base;  // genuine float64 weights: not float32 values
    for (auto& [name, t] : f64.tensors)
      for (double& v : t.values) v *= 1 + 3e-10;
    save("f64.safetensors", f64, "F64");
    TensorFile mixed = base;  // float32 weights of mixed magnitudes: G - G^T is not exact in double
    for (auto& [name, t] : mixed.tensors)
      if (name.find(".W") != std::string::npos || name.find(".F") != std::string::npos)
        for (size_t i = 0; i < t.values.size(); ++i) t.values[i] *= i % 5 == 0 ? 1e5 : i % 7 == 0 ? 1e-7 : 1;
    save("mixed.safetensors", mixed);
    TensorFile zero = base;
    for (double& v : zero.tensors["params.BiLipBlock.mon_0.Fq"].values) v = 0;
    save("zero.safetensors", zero);
    TensorFile logtau0 = base;
    for (auto& [name, t] : logtau0.tensors)
      if (name.size() > 6 && name.compare(name.size() - 6, 6, "logtau") == 0) t.values = {0.0};
    save("logtau0.safetensors", logtau0);
    TensorFile scale = base;
    for (auto& [name, t] : scale.tensors) {
      const std::string last = name.substr(name.rfind('.') + 1);
      if (last == "a" || last == "fq" || last.rfind("fab", 0) == 0) t.values = {1e30};
    }
    save("scale1e30.safetensors", scale);
    std::string bytes = ReadFileToString(kSmall);
    WriteFileAtomically(Path("trailing.safetensors"), bytes + "junk");
    std::string huge_header = bytes;
    const uint64_t n = uint64_t{200} << 20;
    for (int i = 0; i < 8; ++i) huge_header[i] = static_cast<char>((n >> (8 * i)) & 0xff);
    WriteFileAtomically(Path("huge_header.safetensors"), huge_header);
    uint64_t h = 0;
    for (int i = 7; i >= 0; --i) h = (h << 8) | static_cast<unsigned char>(bytes[i]);
    std::string header = bytes.substr(8, h);
    const std::string key = "\"params.BiLipBlock.uni_0.a\"";
    const size_t at = header.find(key);
    const size_t end = header.find('}', at) + 1;
    std::string dup = header.substr(0, end) + ", " + header.substr(at, end - at) + header.substr(end);
    std::string len(8, '\0');
    for (int i = 0; i < 8; ++i) len[i] = static_cast<char>((dup.size() >> (8 * i)) & 0xff);
    WriteFileAtomically(Path("duplicate.safetensors"), len + dup + bytes.substr(8 + h));
    ::mkfifo(Path("model.fifo").c_str(), 0600);
    fs::create_directories(Path("model_dir.safetensors"));
    WriteFileAtomically(Path("tiny.wkt"), "POLYGON((0 0, 1e-12 0, 1e-12 1e-12, 0 1e-12, 0 0))");
    WriteFileAtomically(Path("huge.wkt"), "POLYGON((0 0, 1e200 0, 1e200 1e200, 0 1e200, 0 0))");
    WriteFileAtomically(Path("bowtie.wkt"), "POLYGON((0 0, 1 1, 1 0, 0 1, 0 0))");
    WriteFileAtomically(Path("labels.csv"), "x,y,label\n0,6,safe\n-7.9,7.9,unsafe\n");
    WriteFileAtomically(Path("bad_label.csv"), "x,y,label\n0,6,2\n");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string Path(const std::string& name) { return *dir_ + "/" + name; }
  static std::string* dir_;
};
std::string* BadInputs::dir_ = nullptr;

// A clean error: the code, one line starting "diffeocert: ", and the parts.
void ExpectCleanError(const CliRun& r, int code, const std::vector<std::string>& parts) {
  EXPECT_EQ(r.code, code) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("diffeocert: ", 0), 0u) << r.err;
  for (const std::string& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << r.err << "lacks: " << p;
}

// A verdict (0, 1 or 2), never 70.
void ExpectVerdict(const CliRun& r, int code) {
  EXPECT_EQ(r.code, code) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("diffeocert certify: "), std::string::npos) << r.err;
}

const std::string kCorridor = " --scenario corridor --no-coverage --no-local-bounds --json /dev/null";

TEST_F(BadInputs, ModelFilesThatAreNotRegularFiles) {
  ExpectCleanError(Diffeocert("info --model /dev/zero"), 66, {"/dev/zero", "not a regular file (character device)"});
  ExpectCleanError(Diffeocert("info --model " + Path("model.fifo")), 66, {"model.fifo", "not a regular file (FIFO)"});
  ExpectCleanError(Diffeocert("info --model " + Path("model_dir.safetensors")), 66, {"is a directory"});
  ExpectCleanError(Diffeocert("info --model /nonexistent/m.safetensors"), 66, {"/nonexistent/m.safetensors"});
}

TEST_F(BadInputs, MalformedModelFiles) {
  ExpectCleanError(Diffeocert("info --model " + Path("huge_header.safetensors")), 65, {"header too large"});
  ExpectCleanError(Diffeocert("info --model " + Path("duplicate.safetensors")), 65,
                   {"duplicate.safetensors", "params.BiLipBlock.uni_0.a\" twice"});
  ExpectCleanError(Diffeocert("info --model " + Path("trailing.safetensors")), 65, {"4 trailing bytes"});
  ExpectCleanError(Diffeocert("certify --model " + Path("zero.safetensors") + kCorridor), 65,
                   {"zero.safetensors", "params.BiLipBlock.mon_0.Fq", "all-zero"});
}

// Each of these ended in exit 70 ("precondition failed" or "inexact G - G^T").
TEST_F(BadInputs, ModelsTheFormatAllowsGetAVerdict) {
  ExpectVerdict(Diffeocert("certify --model " + Path("f64.safetensors") + kCorridor), 0);
  ExpectVerdict(Diffeocert("certify --model " + Path("mixed.safetensors") + kCorridor), 0);
  ExpectVerdict(Diffeocert("certify --model " + Path("logtau0.safetensors") + kCorridor), 0);
  ExpectVerdict(Diffeocert("certify --model " + Path("scale1e30.safetensors") + kCorridor), 0);
}

TEST_F(BadInputs, DegenerateRequestsGetAVerdict) {
  // Centre on the boundary: the lower bound is 0, nothing positive to certify.
  ExpectVerdict(Diffeocert("certify --model " + kSmall + kCorridor + " --center-point -8,-8"), 2);
  ExpectVerdict(Diffeocert("certify --model " + kSmall + kCorridor + " --radius 0"), 0);
  // Search alone proves nothing: with --radius max, inconclusive.
  ExpectVerdict(Diffeocert("certify --model " + kSmall + kCorridor + " --method search"), 2);
  ExpectVerdict(Diffeocert("certify --model " + kSmall + kCorridor + " --center 1e300,0"), 2);
  const std::string rest = " --no-coverage --no-local-bounds --json /dev/null";
  ExpectVerdict(Diffeocert("certify --model " + kSmall + " --safe-set " + Path("tiny.wkt") +
                           " --center-point 5e-13,5e-13" + rest),
                2);
  ExpectVerdict(Diffeocert("certify --model " + kSmall + " --safe-set " + Path("huge.wkt") +
                           " --center-point 5e199,5e199" + rest),
                2);
}

TEST_F(BadInputs, FlagsAreCheckedWithTheirRange) {
  for (const char* t : {"0", "-1", "100000"})
    ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --threads " + t), 64,
                     {"--threads", "not in range 1 to 1024"});
  ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --center nan,0"), 64,
                   {"--center", "\"nan\" is not a finite number"});
  ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --center inf,0"), 64, {"--center"});
  ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --radius -1"), 64, {"--radius"});
  ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --tolerance 2"), 64, {"--tolerance"});
  ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --lambda inf"), 64, {"--lambda"});
  ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --input-scale 0"), 64, {"--input-scale"});
  ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --radious 3"), 64,
                   {"certify: unknown flag --radious (did you mean --radius?)"});
  ExpectCleanError(Diffeocert("certfy --model " + kSmall), 64, {"unknown command certfy (did you mean certify?)"});
  ExpectCleanError(Diffeocert("certify --scenario corridor"), 64, {"--model is required"});
}

TEST_F(BadInputs, PointFiles) {
  ExpectCleanError(Diffeocert("eval --model " + kSmall + " --points -", "echo '0 6' |"), 65,
                   {"<stdin>: line 1", "expected 2 comma-separated numbers"});
  const CliRun three =
      Diffeocert("eval --model " + kSmall + " --points -", "printf '0.5 0.8\\n0.1,0.2\\n0.3,0.4\\n' |");
  ExpectCleanError(three, 65, {"line 1"});
  const CliRun sub = Diffeocert("eval --no-jacobian --model " + kSmall + " --points -", "printf '4e-320,0.5\\n' |");
  EXPECT_EQ(sub.code, 0) << sub.err;
  EXPECT_EQ(nlohmann::json::parse(sub.out)["g"].size(), 1u);
  ExpectCleanError(Diffeocert("eval --model " + kSmall + " --points /dev/zero"), 66, {"not a regular file"});
}

// Before: residual [null], unconverged 0, exit 0.
TEST_F(BadInputs, InverseOfAnOverflowingPointIsNotConverged) {
  const CliRun r = Diffeocert("inverse --model " + kSmall + " --points -", "echo '1e300,1e300' |");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("did not converge"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["stats"]["unconverged"], 1);
  EXPECT_TRUE(j["residual"][0].is_null());
}

TEST_F(BadInputs, DataLabels) {
  ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --data " + Path("bad_label.csv")), 65,
                   {"bad_label.csv", "line 2", "label"});
  // The fuzzer's finding (fuzz/corpus/labelled_mat_fuzzer/): 326 bytes that made libmatio ask for 2.8 GB.
  const std::string finding = testing::SourceDir() + "/fuzz/corpus/labelled_mat_fuzzer/finding-name-length-2.8GB.mat";
  ExpectCleanError(Diffeocert("certify --model " + kSmall + kCorridor + " --data " + finding), 65,
                   {"finding-name-length-2.8GB.mat", "the array at byte 128", "2788656213-byte name"});
  const std::string json = Path("with_data.json");
  const CliRun r =
      Diffeocert("certify --model " + kSmall + " --scenario corridor --no-coverage --no-local-bounds --data " +
                 Path("labels.csv") + " --json " + json);
  EXPECT_LE(r.code, 2) << r.err;
  const auto cert = testing::ReadJson(json);
  EXPECT_EQ(cert["data"]["path"], Path("labels.csv"));
  EXPECT_EQ(cert["data"]["sha256"], Sha256Hex(ReadFileToString(Path("labels.csv"))));
  EXPECT_EQ(cert["data"]["points"], 2);
  EXPECT_EQ(cert["properties"]["data"]["safe_points"], 1);
  EXPECT_EQ(cert["properties"]["data"]["unsafe_points"], 1);
}

TEST_F(BadInputs, OutputsNeverDamageInputs) {
  const std::string model = Path("model_copy.safetensors");
  WriteFileAtomically(model, ReadFileToString(kSmall));
  const std::string before = Sha256Hex(ReadFileToString(model));
  ExpectCleanError(Diffeocert("certify --model " + model + " --scenario corridor --json " + model), 64,
                   {"--json " + model + " is the same file as the input --model"});
  fs::create_symlink(model, Path("model_link.json"));
  ExpectCleanError(Diffeocert("info --model " + model + " --json " + Path("model_link.json")), 64, {"same file"});
  EXPECT_EQ(Sha256Hex(ReadFileToString(model)), before);
  const std::string wkt = Path("set_copy.wkt");
  WriteFileAtomically(wkt, "POLYGON((-8 -8, 8 -8, 8 8, -8 8, -8 -8))");
  ExpectCleanError(Diffeocert("certify --model " + kSmall + " --safe-set " + wkt + " --center-point 0,6 --html " + wkt),
                   64, {"--html", "same file as the input --safe-set"});
}

// Before: --checkpoint naming the config, the data or --out deleted it
// (after "wrote" for --out); --log or --report = --out overwrote the model
// with JSON; --log = --report and --checkpoint = --log lost the log. Every
// clash is refused before training, through links and other spellings too.
TEST_F(BadInputs, TrainOutputsNeverDestroyInputsOrEachOther) {
  const std::string sub = Path("train_clash");
  fs::create_directories(sub + "/d");
  const std::string data = sub + "/data.csv";
  WriteFileAtomically(data, "x,y,label\n0,6,safe\n-7.9,7.9,unsafe\n");
  const std::string wkt = sub + "/set.wkt";
  WriteFileAtomically(wkt, "POLYGON((-8 -8, 8 -8, 8 8, -8 8, -8 -8))");
  const std::string cfg = sub + "/c.train.json";
  WriteFileAtomically(cfg,
                      "{\"depth\": 2, \"units\": [4, 4], \"epochs\": 1, \"batch_size\": 16, \"data\": "
                      "{\"safe_samples\": 20, \"boundary_samples\": 20, \"outside_samples\": 5, "
                      "\"near_boundary_samples\": 5}}");
  const std::string cfg_data = sub + "/with_data.train.json";
  WriteFileAtomically(cfg_data, "{\"depth\": 2, \"units\": [4, 4], \"epochs\": 1, \"data_file\": \"" + data + "\"}");
  const std::string model = sub + "/m.safetensors";
  WriteFileAtomically(model, ReadFileToString(kSmall));
  ASSERT_EQ(::link(cfg.c_str(), (sub + "/cfg_hardlink").c_str()), 0);
  fs::create_symlink(data, sub + "/data_link");
  std::map<std::string, std::string> before;
  for (const std::string& f : {cfg, cfg_data, data, wkt, model}) before[f] = Sha256Hex(ReadFileToString(f));
  const std::string train = "train --quiet --config " + cfg + " ";
  const std::string out = sub + "/new.safetensors";
  struct Case {
    std::string args;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {train + "--out " + out + " --checkpoint " + cfg,
       {"--checkpoint " + cfg + " is the same file as the input --config " + cfg}},
      {train + "--out " + out + " --checkpoint " + sub + "/cfg_hardlink", {"--checkpoint", "input --config " + cfg}},
      {train + "--out " + out + " --data " + data + " --checkpoint " + data, {"--checkpoint", "input --data " + data}},
      {train + "--out " + out + " --data " + data + " --log " + sub + "/data_link", {"--log", "input --data " + data}},
      {"train --quiet --config " + cfg_data + " --out " + out + " --checkpoint " + data,
       {"--checkpoint " + data, "input data_file of --config " + cfg_data}},
      {train + "--out " + out + " --safe-set " + wkt + " --report " + wkt, {"--report", "input --safe-set " + wkt}},
      {train + "--out " + out + " --checkpoint " + out,
       {"--checkpoint " + out + " is the same file as the output --out " + out}},
      {train + "--out " + model + " --log " + model,
       {"--log " + model + " is the same file as the output --out " + model}},
      {train + "--out " + model + " --report " + sub + "/./m.safetensors", {"--report", "the output --out " + model}},
      {train + "--out " + out + " --log " + sub + "/l.json --report " + sub + "/d/../l.json",
       {"--report " + sub + "/d/../l.json is the same file as the output --log " + sub + "/l.json"}},
      {train + "--out " + out + " --log " + sub + "/l.json --checkpoint " + sub + "/l.json",
       {"--checkpoint", "the output --log " + sub + "/l.json"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    ExpectCleanError(Diffeocert(c.args), 64, c.parts);
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(sub + "/l.json"));
    for (const auto& [f, sha] : before) EXPECT_EQ(Sha256Hex(ReadFileToString(f)), sha) << f;
  }
}

// Before: the self-referencing alias crashed certify (SIGSEGV); the alias
// bomb ended in an uncaught bad_alloc after 15 s and 3.9 GB; trailing
// garbage after the JSON and a later YAML document were accepted; a name not
// in UTF-8 failed as "cannot render the json report" without file or key.
TEST_F(BadInputs, PropertyFilesThatExpandOrHideContent) {
  const std::string run = "certify --model " + kSmall + " --no-coverage --no-local-bounds --json /dev/null --property ";
  const std::string self = Path("self.yaml");
  WriteFileAtomically(self, "safe_set: &a {geojson: *a}\n");
  ExpectCleanError(Diffeocert(run + self), 65, {self + ":1: safe_set.geojson: nested more than 64 levels deep"});
  std::string bomb = "safe_set:\n  geojson:\n    a0: &a0 [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]\n";
  for (int i = 1; i <= 9; ++i) {
    bomb += "    a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) bomb += (k ? ", *a" : "*a") + std::to_string(i - 1);
    bomb += "]\n";
  }
  const std::string bomb_file = Path("bomb.yaml");
  WriteFileAtomically(bomb_file, bomb);
  const auto t0 = std::chrono::steady_clock::now();
  ExpectCleanError(Diffeocert(run + bomb_file), 65,
                   {bomb_file, "safe_set.geojson: expands to more than 1048576 values"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  const std::string trailing = Path("trailing.json");
  WriteFileAtomically(trailing, "{\"safe_set\": \"corridor\", \"center_point\": [0, 6]} garbage");
  ExpectCleanError(Diffeocert(run + trailing), 65, {trailing + ": not valid JSON at byte 50"});
  const std::string two = Path("two.yaml");
  WriteFileAtomically(two, "safe_set: corridor\ncenter_point: [0, 6]\n---\nradius: 100\n");
  ExpectCleanError(Diffeocert(run + two), 65, {two + ":4: a second YAML document (2 in all)"});
  const std::string latin1 = Path("latin1.yaml");
  WriteFileAtomically(latin1, "name: caf\xe9\nsafe_set: corridor\ncenter_point: [0, 6]\n");
  ExpectCleanError(Diffeocert(run + latin1), 65, {latin1 + ":1: name: not valid UTF-8"});
}

// Before: a FIFO image hung certify; a folder or /dev/zero was 65
// "unsupported image format"; a PGM declaring 100000 x 100000 pixels
// allocated them (exit 70, bad_alloc). `timeout` keeps a hang a failure.
TEST_F(BadInputs, OccupancyMapImagesThatAreNotFilesOrTooLarge) {
  const std::string sub = Path("maps");
  fs::create_directories(sub + "/dir.pgm");
  ::mkfifo((sub + "/fifo.pgm").c_str(), 0600);
  WriteFileAtomically(sub + "/huge.pgm", "P5\n100000 100000\n255\n");
  const std::string yaml = sub + "/map.yaml";
  auto certify = [&](const std::string& image) {
    WriteFileAtomically(yaml, "image: " + image +
                                  "\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
                                  "free_thresh: 0.196\n");
    return Diffeocert(
        "certify --model " + kSmall + " --safe-set " + yaml + " --center-point 1,1 --no-coverage --json /dev/null",
        "timeout 20");
  };
  ExpectCleanError(certify("fifo.pgm"), 66,
                   {yaml + ": image " + sub + "/fifo.pgm: cannot open image (not a regular file (FIFO); give a file)"});
  ExpectCleanError(certify("dir.pgm"), 66, {"dir.pgm: cannot open image (is a directory, not a file)"});
  ExpectCleanError(certify("/dev/zero"), 66, {"/dev/zero: cannot open image (not a regular file (character device)"});
  ExpectCleanError(certify("huge.pgm"), 65,
                   {"huge.pgm: image of 100000 x 100000 = 10000000000 pixels, more than the limit of 268435456"});
}

// Before: each of these ended in exit 70, ran past 60 s, or was taken silently.
TEST_F(BadInputs, TrainConfigsAndFlagsOutOfRange) {
  const std::string small =
      "\"depth\": 2, \"units\": [4], \"epochs\": 3, \"data\": {\"safe_samples\": 50, \"boundary_samples\": 50, "
      "\"outside_samples\": 5, \"near_boundary_samples\": 5}";
  const std::string out = Path("never.safetensors");
  auto train = [&](const std::string& config, const std::string& flags = "") {
    const std::string path = Path("t.train.json");
    WriteFileAtomically(path, config);
    return Diffeocert("train --quiet --config " + path + " --out " + out + " " + flags, "timeout 60");
  };
  const std::string cfg = Path("t.train.json");
  ExpectCleanError(train("{\"units\": [100000000]}"), 65,
                   {cfg, "train config: units: every entry must be in [1, 4096]"});
  ExpectCleanError(train("{\"data\": {\"safe_samples\": 2147483647}}"), 65,
                   {"train config: data.safe_samples: must be in [1, 10000000]"});
  ExpectCleanError(train("{\"depth\": 100000}"), 65, {"train config: depth: must be in [1, 256]"});
  ExpectCleanError(train("{\"epochs\": 1, \"epochs\": 100000}"), 65,
                   {cfg + ": epochs: given twice (JSON keys must be unique)"});
  ExpectCleanError(train("{\"data\": {\"seed\": 1, \"seed\": 2}}"), 65, {"data.seed: given twice"});
  ExpectCleanError(train("{" + small + ", \"coverage_grid_step\": 1e-9}"), 65,
                   {"train config: coverage_grid_step: 1e-09 puts", "grid points on the safe set's bounding box"});
  ExpectCleanError(train("{" + small + ", \"peak_learning_rate\": 1e30}"), 65,
                   {"training diverged at epoch", "is not finite (peak_learning_rate 1e+30)", "no model was written"});
  for (const char* flag : {"--epochs 0", "--epochs -1", "--seed -1"})
    ExpectCleanError(train("{" + small + "}", flag), 64,
                     {std::string(flag).substr(0, std::string(flag).find(' ')) + ": Value", "not in range"});
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".log.jsonl"));
  EXPECT_FALSE(fs::exists(out + ".report.json"));
}

// Sphere-world settings (train --sphere-world): each refused before a model is written.
TEST_F(BadInputs, TrainSphereWorldSettings) {
  const std::string annulus = Path("annulus.wkt");
  WriteFileAtomically(annulus, "POLYGON((0 0, 4 0, 4 4, 0 4, 0 0), (1.5 1.5, 1.5 2.5, 2.5 2.5, 2.5 1.5, 1.5 1.5))");
  const std::string small =
      "\"depth\": 2, \"units\": [4], \"epochs\": 2, \"goal_world\": [0.5, 3.5], \"safe_set\": \"" + annulus +
      "\", \"normalization\": {\"scale\": [0.25, 0.25], \"offset\": [0, 0]}, \"data\": {\"safe_samples\": 50, "
      "\"boundary_samples\": 50, \"outside_samples\": 5, \"near_boundary_samples\": 5}";
  const std::string out = Path("never-sphere.safetensors");
  auto train = [&](const std::string& config, const std::string& flags = "") {
    const std::string path = Path("s.train.json");
    WriteFileAtomically(path, config);
    return Diffeocert("train --quiet --no-report --config " + path + " --out " + out + " " + flags, "timeout 60");
  };
  ExpectCleanError(train("{" + small + ", \"sphere_world\": {\"enabled\": true, \"margin\": 0}}"), 65,
                   {"s.train.json: train config: sphere_world.margin: must be finite and > 0"});
  ExpectCleanError(train("{" + small + ", \"sphere_world\": {\"enabled\": \"yes\"}}"), 65,
                   {"s.train.json: sphere_world.enabled: expected true or false"});
  ExpectCleanError(train("{" + small + ", \"sphere_world\": {\"weight\": -1}}"), 65,
                   {"train config: sphere_world.weight: must be finite and >= 0"});
  ExpectCleanError(train("{" + small + ", \"sphere_world\": {\"margin\": 5}}", "--sphere-world"), 65,
                   {"train config: sphere_world.margin: 5 is not below the disk radius",
                    "annulus.wkt: polygon 0 hole 0", "lower the margin or raise sphere_world.radius_scale"});
  ExpectCleanError(train("{\"depth\": 2, \"units\": [4], \"epochs\": 2, \"data\": {\"safe_samples\": 50, "
                         "\"boundary_samples\": 50, \"outside_samples\": 5, \"near_boundary_samples\": 5}}",
                         "--sphere-world"),
                   65, {"corridor: sphere_world: the safe set has no holes (nothing to map onto a disk)"});
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".log.jsonl"));
}

TEST_F(BadInputs, CertifyFlagsThatOverflowOrSignZero) {
  // Before: exit 70 "ExactSweepOptions::anchor_model must be finite".
  const CliRun scale = Diffeocert("certify --model " + kSmall + kCorridor + " --input-scale 1e308");
  EXPECT_EQ(scale.code, 64) << scale.err;
  EXPECT_NE(scale.err.find("diffeocert: normalization: x_model = scale * x_world + offset (scale 1e+308, 1e+308) "
                           "overflows: the centre point (0, 6) maps to (0.5, inf)"),
            std::string::npos)
      << scale.err;
  // Before: "certified at radius -0".
  const CliRun zero = Diffeocert("certify --model " + kSmall + kCorridor + " --radius -0");
  EXPECT_EQ(zero.code, 0) << zero.err;
  EXPECT_NE(zero.err.find("certified at radius 0 "), std::string::npos) << zero.err;
  EXPECT_EQ(zero.err.find("-0"), std::string::npos) << zero.err;
}

// Before: a 200 MB tensor of an unexpected name was read (2.5 s, 600 MB)
// before it was refused; under a 700 MB address-space limit, exit 70 bad_alloc.
TEST_F(BadInputs, StrayTensorIsRefusedFromTheHeader) {
  const std::string bytes = ReadFileToString(kSmall);
  uint64_t h = 0;
  for (int i = 7; i >= 0; --i) h = (h << 8) | static_cast<unsigned char>(bytes[i]);
  nlohmann::json header = nlohmann::json::parse(bytes.substr(8, h));
  const uint64_t data = bytes.size() - 8 - h, extra = uint64_t{50'000'000} * 4;
  header["params.BiLipBlock.extra"] = {
      {"dtype", "F32"}, {"shape", {50'000'000}}, {"data_offsets", {data, data + extra}}};
  const std::string text = header.dump();
  std::string len(8, '\0');
  for (int i = 0; i < 8; ++i) len[i] = static_cast<char>((text.size() >> (8 * i)) & 0xff);
  const std::string path = Path("stray.safetensors");
  WriteFileAtomically(path, len + text + bytes.substr(8 + h));
  fs::resize_file(path, 8 + text.size() + data + extra);  // sparse: 200 MB of zeros
  ExpectCleanError(Diffeocert("info --model " + path, "ulimit -v 700000;"), 65,
                   {path + ": tensor params.BiLipBlock.extra: unexpected tensor name"});
  fs::remove(path);
}

TEST_F(BadInputs, WriteErrorsAre73AndDevicesStayDevices) {
  ExpectCleanError(Diffeocert("certify --model " + kSmall + " --scenario corridor --no-coverage --json /dev/full"), 73,
                   {"/dev/full", "No space left on device"});
  ExpectCleanError(Diffeocert("info --model " + kSmall + " --json /no/such/folder/x.json"), 73, {"does not exist"});
  ExpectCleanError(Diffeocert("info --model " + kSmall + " --json " + *dir_), 73, {"is a directory"});
  const std::string node = Path("null");
  if (::mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
    // Before: as root, --json /dev/null turned /dev/null into an empty regular file.
    EXPECT_EQ(Diffeocert("certify --model " + kSmall + " --scenario corridor --no-coverage --json " + node +
                         " --html " + node + "2")
                  .code,
              0);
    struct stat st {};
    ASSERT_EQ(::lstat(node.c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode));
  }
}

// Before: --markdown $GITHUB_STEP_SUMMARY replaced what earlier steps wrote.
TEST_F(BadInputs, MarkdownAppendsToTheStepSummary) {
  const std::string summary = Path("step_summary.md");
  WriteFileAtomically(summary, "# earlier step\n");
  const std::string run = "certify --model " + kSmall + kCorridor + " --radius 0.1 --markdown " + summary;
  CliRun r = Diffeocert(run, "GITHUB_STEP_SUMMARY=" + summary);
  EXPECT_EQ(r.code, 0) << r.err;
  std::string text = ReadFileToString(summary);
  EXPECT_EQ(text.rfind("# earlier step\n", 0), 0u);
  EXPECT_NE(text.find("CERTIFIED"), std::string::npos);
  const auto reports = [](const std::string& t) {  // summaries in the file
    int n = 0;
    for (size_t at = t.find("## diffeocert: "); at != std::string::npos; at = t.find("## diffeocert: ", at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(reports(text), 1);
  const std::string other = Path("other.md");
  WriteFileAtomically(other, "kept\n");
  r = Diffeocert("certify --model " + kSmall + kCorridor + " --radius 0.1 --markdown-append --markdown " + other);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadFileToString(other).rfind("kept\n", 0), 0u);
  r = Diffeocert(run);  // without the variable: replaced
  EXPECT_EQ(r.code, 0) << r.err;
  // Replaced: the earlier step's text gone, one summary. (It compared sizes
  // before, which depends on the digits of the timings in each summary.)
  text = ReadFileToString(summary);
  EXPECT_EQ(text.find("# earlier step"), std::string::npos);
  EXPECT_EQ(reports(text), 1);
  EXPECT_EQ(text.rfind("## diffeocert: ", 0), 0u);
}

TEST_F(BadInputs, ReportOfSomethingThatIsNotACertificate) {
  WriteFileAtomically(Path("not.json"), "{\"schema\": 3");
  ExpectCleanError(Diffeocert("report --certificate " + Path("not.json") + " --html " + Path("r.html")), 65,
                   {"not valid JSON"});
  ExpectCleanError(Diffeocert("report --certificate /dev/zero --html " + Path("r.html")), 66, {"not a regular file"});
}

}  // namespace
}  // namespace diffeocert
