// The HTML report as a reviewer sees it: headless Chromium (Debian's) renders
// it with no network and no JavaScript, and the screenshot (decoded with
// libpng) is not blank, has the verdict's banner and its figures drawn: their
// palette's colours fill the figure areas. The standalone SVGs likewise.
#include <gtest/gtest.h>
#include <png.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "tests/support/test_support.h"
#include <diffeocert/src/safetensors.h>

namespace diffeocert {
namespace {

namespace fs = std::filesystem;

const std::string kSource = DIFFEOCERT_SOURCE_DIR;
const std::string kModel = kSource + "/models/corridor-high-coverage.safetensors";
const std::string kProperty = kSource + "/examples/corridor.property.yaml";

struct Image {
  int width = 0, height = 0;
  std::vector<std::array<uint8_t, 3>> pixels;  // row-major RGB
  const std::array<uint8_t, 3>& at(int x, int y) const { return pixels[static_cast<size_t>(y) * width + x]; }
};

Image ReadPng(const std::string& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) throw std::runtime_error(path + ": " + image.message);
  image.format = PNG_FORMAT_RGB;
  std::vector<uint8_t> buffer(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, buffer.data(), 0, nullptr))
    throw std::runtime_error(path + ": " + image.message);
  Image out;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.pixels.resize(static_cast<size_t>(out.width) * out.height);
  for (size_t i = 0; i < out.pixels.size(); ++i) out.pixels[i] = {buffer[3 * i], buffer[3 * i + 1], buffer[3 * i + 2]};
  return out;
}

std::string Chromium() {
  for (const char* name : {"chromium", "chromium-browser"})
    if (std::system((std::string("command -v ") + name + " > /dev/null 2>&1").c_str()) == 0) return name;
  return "";
}

int Shell(const std::string& command) { return WEXITSTATUS(std::system(command.c_str())); }

// A screenshot of `url` at width x height with a fresh profile, no network
// services. Headless chromium now and then hangs after writing nothing (seen
// once in ~20 suite runs: "on_device_model service disconnect", the suite
// then waited 17 minutes): each attempt is killed after 90 s, and a hung or
// failed attempt is retried twice with a new profile.
Image Screenshot(const std::string& url, const std::string& png, int width, int height) {
  const std::string profile = testing::TempDir() + "/chromium-profile";
  std::string logs;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    fs::remove_all(profile);
    fs::remove(png);
    fs::create_directories(profile);
    const std::string cmd = "timeout -k 5 90 " + Chromium() +
                            " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                            " --disable-background-networking --disable-component-update --disable-sync"
                            " --hide-scrollbars --user-data-dir=" +
                            profile + " --screenshot=" + png + " --window-size=" + std::to_string(width) + "," +
                            std::to_string(height) + " " + url + " > " + png + ".log 2>&1";
    const int code = Shell(cmd);
    fs::remove_all(profile);
    if (code == 0 && fs::exists(png)) return ReadPng(png);
    logs += "attempt " + std::to_string(attempt) + " (exit " + std::to_string(code) +
            (code == 124 ? ", timed out" : "") + "): " + ReadFileToString(png + ".log") + "\n";
  }
  throw std::runtime_error("chromium failed three times: " + logs);
}

struct Box {
  int x0, y0, x1, y1;
};

// Pixels within `tolerance` (sum of channel differences) of `hex`, in a box.
int CountColour(const Image& im, const char* hex, int tolerance, std::optional<Box> box = std::nullopt) {
  unsigned r, g, b;
  std::sscanf(hex, "#%02x%02x%02x", &r, &g, &b);
  const Box bx = box.value_or(Box{0, 0, im.width, im.height});
  int n = 0;
  for (int y = bx.y0; y < std::min(bx.y1, im.height); ++y)
    for (int x = bx.x0; x < std::min(bx.x1, im.width); ++x) {
      const auto& p = im.at(x, y);
      if (std::abs(p[0] - static_cast<int>(r)) + std::abs(p[1] - static_cast<int>(g)) +
              std::abs(p[2] - static_cast<int>(b)) <=
          tolerance)
        ++n;
    }
  return n;
}

int NonWhite(const Image& im, std::optional<Box> box = std::nullopt) {
  const Box bx = box.value_or(Box{0, 0, im.width, im.height});
  int n = 0;
  for (int y = bx.y0; y < std::min(bx.y1, im.height); ++y)
    for (int x = bx.x0; x < std::min(bx.x1, im.width); ++x) {
      const auto& p = im.at(x, y);
      if (p[0] + p[1] + p[2] < 735) ++n;
    }
  return n;
}

class ScreenshotTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::TempDir());
    const std::string bin = DIFFEOCERT_BINARY;
    ASSERT_EQ(Shell(bin + " certify --model " + kModel + " --property " + kProperty + " --no-search --html " + *dir_ +
                    "/report.html --figures " + *dir_ + "/fig --json " + *dir_ + "/c.json 2> /dev/null"),
              0);
    std::ofstream(*dir_ + "/big.yaml") << std::string(ReadFileToString(kProperty))
                                              .replace(ReadFileToString(kProperty).find("radius: max"), 11,
                                                       "radius: 3.0");
    ASSERT_EQ(Shell(bin + " certify --model " + kModel + " --property " + *dir_ + "/big.yaml --no-search --html " +
                    *dir_ + "/violated.html --figures " + *dir_ + "/vfig --json " + *dir_ + "/v.json 2> /dev/null"),
              1);
  }
  void SetUp() override {
    if (Chromium().empty())
      GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh installs Debian's chromium): "
                      "the report's screenshot test did not run";
  }
  static std::string* dir_;
};
std::string* ScreenshotTest::dir_ = nullptr;

TEST_F(ScreenshotTest, ReportPageIsNotBlankAndItsFiguresAreDrawn) {
  const Image im = Screenshot("file://" + *dir_ + "/report.html", *dir_ + "/page.png", 1200, 4200);
  ASSERT_EQ(im.width, 1200);
  ASSERT_EQ(im.height, 4200);
  EXPECT_GT(NonWhite(im), im.width * im.height / 20) << "the page is (nearly) blank";
  // The CERTIFIED banner's green fills a band near the top.
  EXPECT_GT(CountColour(im, "#dafbe1", 12, Box{0, 0, 1200, 700}), 80000);
  // The figures, by their palette: paths to the training goal and to the unseen
  // goal, the witness and radius red, X' and the ball blue, the centre's gold.
  EXPECT_GT(CountColour(im, "#953800", 60), 1000) << "paths to the training goal";
  EXPECT_GT(CountColour(im, "#8250df", 60), 600) << "paths to the unseen goal";
  EXPECT_GT(CountColour(im, "#cf222e", 60), 300) << "witness and radius";
  EXPECT_GT(CountColour(im, "#bf8700", 60), 100) << "centre";
  // X' (blue at 16% over the safe set's green) and the ball (over white), filled.
  EXPECT_GT(CountColour(im, "#b9e4e0", 24), 20000) << "X' filled";
  EXPECT_GT(CountColour(im, "#d8e7f9", 16), 5000) << "the ball filled";
}

TEST_F(ScreenshotTest, EachStandaloneFigureIsDrawnWithAxes) {
  struct Expect {
    std::string name;
    std::vector<std::pair<const char*, int>> colours;  // colour, least pixels
    int plot_bottom;                                   // the plot area's lower edge (svg_plot layout)
  };
  const std::vector<Expect> figures = {
      {"world", {{"#953800", 300}, {"#8250df", 300}, {"#cf222e", 60}, {"#bf8700", 40}}, 454},
      {"zspace", {{"#0969da", 300}, {"#953800", 100}, {"#bf8700", 40}}, 454},
      {"clearance", {{"#0969da", 300}, {"#cf222e", 300}}, 334}};
  for (const auto& e : figures) {
    SCOPED_TRACE(e.name);
    const Image im =
        Screenshot("file://" + *dir_ + "/fig/figure-" + e.name + ".svg", *dir_ + "/" + e.name + ".png", 700, 620);
    EXPECT_GT(NonWhite(im, Box{80, 40, 640, e.plot_bottom - 10}), 6000) << "empty plot area";
    for (const auto& [c, least] : e.colours) EXPECT_GT(CountColour(im, c, 60), least) << c;
    EXPECT_GT(NonWhite(im, Box{0, 40, 70, e.plot_bottom}), 200) << "no y tick labels or axis label";
    EXPECT_GT(NonWhite(im, Box{80, e.plot_bottom + 8, 640, e.plot_bottom + 100}), 500) << "no x ticks, label or legend";
  }
}

TEST_F(ScreenshotTest, ViolatedReportHasARedBannerAndTheLeak) {
  const Image page = Screenshot("file://" + *dir_ + "/violated.html", *dir_ + "/violated.png", 1200, 5200);
  EXPECT_GT(CountColour(page, "#ffebe9", 12, Box{0, 0, 1200, 700}), 80000);
  const Image leak = Screenshot("file://" + *dir_ + "/vfig/figure-leak.svg", *dir_ + "/leak.png", 700, 620);
  EXPECT_GT(CountColour(leak, "#ff8182", 30), 100) << "no leak cells drawn";
  EXPECT_GT(CountColour(leak, "#82071e", 40), 100) << "no boundary drawn inside the ball";
}

}  // namespace
}  // namespace diffeocert
