// `certify --property`, flags over the file, errors naming the line, standalone
// figures, and progress on a terminal only.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>

#include "tests/support/test_support.h"
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>

namespace diffeocert {
namespace {

namespace fs = std::filesystem;

struct ProcessResult {
  int code;
  std::string out, err;
};

ProcessResult Shell(const std::string& command) {
  const std::string dir = testing::TempDir();
  const std::string cmd = command + " > " + dir + "/o.txt 2> " + dir + "/e.txt";
  const int status = std::system(cmd.c_str());
  return {WEXITSTATUS(status), ReadFileToString(dir + "/o.txt"), ReadFileToString(dir + "/e.txt")};
}

ProcessResult Certify(const std::string& args) { return Shell(std::string(DIFFEOCERT_BINARY) + " certify " + args); }

const std::string kSource = DIFFEOCERT_SOURCE_DIR;
const std::string kModel = kSource + "/models/corridor-high-coverage.safetensors";
const std::string kCorridor = kSource + "/examples/corridor.property.yaml";
const std::string kRoom = kSource + "/examples/room.property.json";

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST(CertifyPropertyTest, CorridorPropertyFileCertifiesAndIsRecorded) {
  const std::string dir = testing::TempDir();
  const ProcessResult r =
      Certify("--model " + kModel + " --property " + kCorridor + " --no-search --json " + dir + "/c.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json c = testing::ReadJson(dir + "/c.json");
  EXPECT_EQ(c["verdict"], "certified");
  EXPECT_EQ(c["property_file"]["path"], kCorridor);
  EXPECT_EQ(c["property_file"]["sha256"], Sha256Hex(ReadFileToString(kCorridor)));
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["passed"], true);
  EXPECT_EQ(Lines(r.err), 1) << r.err;  // the summary line only: stderr is not a terminal
  EXPECT_EQ(r.err.find("\r"), std::string::npos);
}

// Issue 28: the centre given by the property file was recorded as "--center-point".
TEST(CertifyPropertyTest, CenterSourceNamesWhoGaveTheCentre) {
  const std::string dir = testing::TempDir();
  // Without coverage the file's coverage gate is undecided (exit 2); the centre is what this is about.
  const std::string quick = " --no-search --no-coverage --no-local-bounds --no-figures --json " + dir + "/c.json";
  ASSERT_EQ(Certify("--model " + kModel + " --property " + kCorridor + quick).code, 2);
  EXPECT_EQ(testing::ReadJson(dir + "/c.json")["options"]["center_source"],
            "property file " + kCorridor + " (center_point)");
  ASSERT_EQ(Certify("--model " + kModel + " --property " + kCorridor + " --center-point 0,6" + quick).code, 2);
  EXPECT_EQ(testing::ReadJson(dir + "/c.json")["options"]["center_source"], "--center-point");
}

TEST(CertifyPropertyTest, GeoJsonRoomPropertyFile) {
  const std::string dir = testing::TempDir();
  const ProcessResult r = Certify("--model " + kModel + " --property " + kRoom +
                                  " --no-search --no-local-bounds --json " + dir + "/c.json");
  ASSERT_LE(r.code, 2) << r.err;
  const nlohmann::json c = testing::ReadJson(dir + "/c.json");
  EXPECT_EQ(c["safe_set"]["source"], kSource + "/examples/room_with_pillar.geojson");
  EXPECT_EQ(c["safe_set"]["area"], 252.0);  // 16 x 16 minus the 2 x 2 pillar
  EXPECT_EQ(c["property_name"], "room-with-pillar");
  EXPECT_TRUE(c["properties"].contains("gate_min_coverage"));
  // The witness is on the room's boundary (outer walls or the pillar).
  const double x = c["properties"]["boundary_clearance"]["witness"]["x_world"][0];
  const double y = c["properties"]["boundary_clearance"]["witness"]["x_world"][1];
  const bool outer = std::abs(std::abs(x) - 8) < 1e-9 || std::abs(std::abs(y) - 8) < 1e-9;
  const bool pillar = std::max(std::abs(x), std::abs(y)) == 1;
  EXPECT_TRUE(outer || pillar) << x << ", " << y;
}

TEST(CertifyPropertyTest, FlagsOverrideTheFile) {
  const std::string dir = testing::TempDir();
  // The file asks for the largest radius; --radius 3 (above r* = 2.458) is violated.
  const ProcessResult r =
      Certify("--model " + kModel + " --property " + kCorridor + " --radius 3 --no-search --no-coverage " +
              "--min-coverage 0.5 --json " + dir + "/c.json");
  EXPECT_EQ(r.code, 1) << r.err;
  const nlohmann::json c = testing::ReadJson(dir + "/c.json");
  EXPECT_EQ(c["radius"], 3.0);
  EXPECT_EQ(c["radius_mode"], "given");
  EXPECT_EQ(c["properties"]["gate_min_coverage"]["limit"], 0.5);
  // A z-space centre on the command line replaces the file's centre point.
  const ProcessResult z =
      Certify("--model " + kModel + " --property " + kCorridor + " --center 0,0 --radius 0.01 --no-search " +
              "--no-coverage --no-local-bounds --no-figures --json " + dir + "/z.json");
  const nlohmann::json cz = testing::ReadJson(dir + "/z.json");
  EXPECT_EQ(cz["center"], nlohmann::json({0.0, 0.0}));
  EXPECT_TRUE(cz["center_point"].is_null());
  (void)z;
}

TEST(CertifyPropertyTest, UnknownKeyIs65NamingTheKeyAndLine) {
  const std::string p = Write("typo.yaml", "safe_set: {scenario: corridor}\ncenter_point: [0, 6]\nradious: 2\n");
  const ProcessResult r = Certify("--model " + kModel + " --property " + p);
  EXPECT_EQ(r.code, 65);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("typo.yaml:3: unknown key \"radious\""), std::string::npos) << r.err;
  EXPECT_EQ(Certify("--model " + kModel + " --property /nonexistent/p.yaml").code, 66);
  EXPECT_EQ(Certify("--model " + kModel + " --property " + Write("p.txt", "a: 1")).code, 64);
  EXPECT_EQ(Certify("--model " + kModel + " --property " + kCorridor + " --min-coverage 95").code, 64);
}

TEST(CertifyPropertyTest, OutputFolderIsCheckedBeforeTheProof) {
  const ProcessResult r = Certify("--model " + kModel + " --property " + kCorridor + " --html /nonexistent/dir/r.html");
  EXPECT_EQ(r.code, 73);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.find("certified"), std::string::npos) << r.err;  // failed before certifying
}

TEST(CertifyPropertyTest, FiguresFolderHasStandaloneSvgs) {
  const std::string dir = testing::TempDir();
  const ProcessResult r =
      Certify("--model " + kModel + " --property " + kCorridor + " --no-search --figures " + dir + "/fig");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"figure-world.svg", "figure-zspace.svg", "figure-clearance.svg"}) {
    const std::string svg = ReadFileToString(dir + "/fig/" + f);
    EXPECT_EQ(svg.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>", 0), 0u) << f;
    EXPECT_NE(svg.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos) << f;
    EXPECT_NE(svg.find("class=\"legend\""), std::string::npos) << f;
  }
  EXPECT_FALSE(fs::exists(dir + "/fig/figure-leak.svg"));
  // A JSON-only certify leaves the figures' data out (it costs more than the
  // proof); --with-figures keeps it, and `report` redraws the same figures
  // from that certificate alone.
  ASSERT_EQ(
      Certify("--model " + kModel + " --property " + kCorridor + " --no-search --json " + dir + "/plain.json").code, 0);
  const nlohmann::json plain = testing::ReadJson(dir + "/plain.json");
  EXPECT_FALSE(plain.contains("figures") && plain["figures"].contains("boundary_image_z")) << "figures' data unasked";
  ASSERT_EQ(Certify("--model " + kModel + " --property " + kCorridor + " --no-search --with-figures --json " + dir +
                    "/c.json")
                .code,
            0);
  EXPECT_TRUE(testing::ReadJson(dir + "/c.json")["figures"].contains("boundary_image_z"));
  EXPECT_EQ(Certify("--model " + kModel + " --property " + kCorridor + " --no-figures --with-figures").code, 64);
  const ProcessResult rep =
      Shell(std::string(DIFFEOCERT_BINARY) + " report --certificate " + dir + "/c.json --figures " + dir + "/fig2");
  ASSERT_EQ(rep.code, 0) << rep.err;
  EXPECT_EQ(ReadFileToString(dir + "/fig2/figure-world.svg"), ReadFileToString(dir + "/fig/figure-world.svg"));
}

// The committed example (examples/corridor.certificate.json, which the README
// quotes) is what this binary gives with the README's command: a change that
// moves a certificate must re-make examples/ (scripts/regenerate-examples.sh).
// Compared less what differs between runs (timings, the creation time, the
// source revision); a difference is shown as the JSON patch naming its fields.
TEST(CertifyPropertyTest, CommittedExampleIsWhatTheBinaryGives) {
  const std::string dir = testing::TempDir();
  // From the source folder, as the README runs it (the certificate records the property's relative path).
  const ProcessResult r =
      Shell("cd " + kSource + " && " + std::string(DIFFEOCERT_BINARY) +
            " certify --model models/corridor.safetensors --property examples/corridor.property.yaml"
            " --quiet --json " +
            dir + "/c.json --html " + dir + "/r.html");  // as regenerate-examples.sh
  ASSERT_EQ(r.code, 0) << r.err;
  auto comparable = [](const std::string& path) {
    nlohmann::json j = testing::WithoutTimings(testing::ReadJson(path));
    j["tool"].erase("revision");
    return j;
  };
  const nlohmann::json want = comparable(kSource + "/examples/corridor.certificate.json");
  const nlohmann::json got = comparable(dir + "/c.json");
  EXPECT_TRUE(want == got) << "examples/ is stale: run `bash scripts/regenerate-examples.sh build/cli/diffeocert`; "
                           << "from examples/ to a fresh run: "
                           << nlohmann::json::diff(want, got).dump().substr(0, 2000);
}

TEST(CertifyPropertyTest, ProgressOnATerminalOnlyAndNotWithQuiet) {
  if (std::system("command -v script > /dev/null 2>&1") != 0) GTEST_SKIP() << "util-linux `script` is not installed";
  const std::string dir = testing::TempDir();
  const std::string certify = std::string(DIFFEOCERT_BINARY) + " certify --model " + kModel + " --property " +
                              kCorridor + " --no-search --json " + dir + "/c.json";
  // `script` runs the command on a pseudo-terminal; its stderr goes to the terminal, captured in the log.
  ProcessResult tty = Shell("script -qec '" + certify + "' " + dir + "/tty.log");
  ASSERT_EQ(tty.code, 0) << tty.err;
  const std::string log = ReadFileToString(dir + "/tty.log");
  EXPECT_NE(log.find("\r\033[Kdiffeocert certify: exact sweep (edge chunks) "), std::string::npos) << log;
  EXPECT_NE(log.find("r* <= 2.44158"), std::string::npos) << log;  // 2.4415724...: an upper bound rounds up
  EXPECT_NE(log.find("coverage"), std::string::npos);
  // The region enumeration's last tile shows every region the certificate counts.
  const nlohmann::json c = testing::ReadJson(dir + "/c.json");
  const int64_t regions = c["properties"]["lipschitz"]["regions"].get<int64_t>();
  EXPECT_GT(regions, 1000);
  const size_t at = log.find("local constants (tiles) ");
  ASSERT_NE(at, std::string::npos) << log;
  EXPECT_NE(log.find(", " + std::to_string(regions) + " regions", at), std::string::npos) << log;
  ProcessResult quiet = Shell("script -qec '" + certify + " --quiet' " + dir + "/quiet.log");
  ASSERT_EQ(quiet.code, 0);
  EXPECT_EQ(ReadFileToString(dir + "/quiet.log").find("exact sweep"), std::string::npos);
}

}  // namespace
}  // namespace diffeocert
