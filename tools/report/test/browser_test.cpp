// The report of the bundled data opens in a real browser: headless Chromium loads index.html, every <img>
// in the DOM it parsed points to a PNG that exists and decodes at the size the page declares, and a
// screenshot of the page is produced and is not blank. Every child process runs under `timeout`, so the
// test stops by itself even when Chromium hangs.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const std::string kBin = std::string(REHAB_BIN_DIR) + "/rehab";
const std::string kData = REHAB_DATA_DIR;

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Runs a shell command with a hard time limit; returns its exit status (124 = timed out).
int run(const std::string& command, int seconds) {
  const std::string bounded = "timeout --kill-after=5 " + std::to_string(seconds) + " " + command;
  const int status = std::system(bounded.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string chromium_command(const fs::path& profile) {
  // The flags keep a headless run offline and self-contained: no sandbox (root in CI), no GPU, no
  // background traffic, a fresh profile in the test's own folder.
  return "chromium --headless --no-sandbox --disable-gpu --disable-dev-shm-usage "
         "--disable-background-networking "
         "--disable-component-update --disable-sync --no-first-run --user-data-dir=" +
         quote(profile.string());
}

class BrowserTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("rehab_browser_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

// Loads `index` in headless Chromium; checks every <img> of the DOM it parsed is a PNG beside the page that
// decodes at its declared size; returns the DOM and how many images it holds.
std::pair<std::string, int> parsed_page(const fs::path& dir, const fs::path& index, const std::string& tag) {
  const fs::path dom = dir / ("dom-" + tag + ".html");
  const int status = run(chromium_command(dir / ("profile-dom-" + tag)) + " --dump-dom " +
                             quote("file://" + index.string()) + " > " + quote(dom.string()) + " 2> " +
                             quote((dir / ("chromium-dom-" + tag + ".log")).string()),
                         90);
  EXPECT_EQ(status, 0) << read_file(dir / ("chromium-dom-" + tag + ".log"));
  const std::string parsed = read_file(dom);
  const std::regex img(R"re(<img src="([^"]+)" width="(\d+)" height="(\d+)")re");
  int images = 0;
  for (auto it = std::sregex_iterator(parsed.begin(), parsed.end(), img); it != std::sregex_iterator();
       ++it) {
    const std::string src = (*it)[1];
    ++images;
    EXPECT_EQ(src.find('/'), std::string::npos) << src << ": images must sit beside index.html";
    const cv::Mat png = cv::imread((index.parent_path() / src).string(), cv::IMREAD_COLOR);
    EXPECT_FALSE(png.empty()) << src << " is missing or does not decode";
    if (png.empty()) continue;
    EXPECT_EQ(png.cols, std::stoi((*it)[2])) << src;
    EXPECT_EQ(png.rows, std::stoi((*it)[3])) << src;
    // A figure is drawn, not blank: dark text and lines on white.
    cv::Mat grey;
    cv::cvtColor(png, grey, cv::COLOR_BGR2GRAY);
    EXPECT_GT(cv::countNonZero(grey < 128), static_cast<int>(grey.total() / 400))
        << src << " is nearly blank";
  }
  return {parsed, images};
}

void expect_self_contained(const std::string& html) {
  EXPECT_EQ(html.find("<script"), std::string::npos) << "the page must work without scripts";
  EXPECT_EQ(html.find("http://"), std::string::npos) << "the page must not fetch anything";
  EXPECT_EQ(html.find("https://"), std::string::npos) << "the page must not fetch anything";
  EXPECT_EQ(html.find("0.000 ± 0.000"), std::string::npos) << "a statistic without data must read n/a";
}

TEST_F(BrowserTest, ReportOfBundledDataLoadsInHeadlessChromium) {
  ASSERT_EQ(run("sh -c 'command -v chromium' >/dev/null", 10), 0)
      << "chromium is not installed: `tools/rig test` installs it (Debian package chromium)";
  const fs::path report = dir_ / "report";
  ASSERT_EQ(run(quote(kBin) + " calibrate " + quote(kData) + " -o " + quote((dir_ / "model.yaml").string()) +
                    " --report " + quote(report.string()) + " > " + quote((dir_ / "calibrate.log").string()) +
                    " 2>&1",
                120),
            0)
      << read_file(dir_ / "calibrate.log");
  const fs::path index = report / "index.html";
  ASSERT_TRUE(fs::exists(index));
  expect_self_contained(read_file(index));

  const auto [parsed, images] = parsed_page(dir_, index, "report");
  ASSERT_NE(parsed.find("Table I"), std::string::npos) << "Chromium did not render the page:\n"
                                                       << parsed.substr(0, 500);
  EXPECT_EQ(images, 8) << "the bundled data should give all eight figures (1, 2, 3, 4, 4b, 5, 6a, 6b)";
  EXPECT_EQ(parsed.find("could not be drawn"), std::string::npos);
  // The modes are ranked by the paired difference to the baseline, with its interval.
  EXPECT_NE(parsed.find("How do the modes rank against the baseline?"), std::string::npos);
  EXPECT_NE(parsed.find("95 % interval"), std::string::npos);
  EXPECT_NE(parsed.find("bootstrap over "), std::string::npos);

  const fs::path shot = dir_ / "screenshot.png";
  ASSERT_EQ(run(chromium_command(dir_ / "profile-shot") +
                    " --hide-scrollbars --window-size=1400,2400 --screenshot=" + quote(shot.string()) + " " +
                    quote("file://" + index.string()) + " > " + quote((dir_ / "chromium-shot.log").string()) +
                    " 2>&1",
                90),
            0)
      << read_file(dir_ / "chromium-shot.log");
  const cv::Mat screen = cv::imread(shot.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(screen.empty()) << "no screenshot";
  EXPECT_EQ(screen.cols, 1400);
  cv::Scalar mean, stddev;
  cv::meanStdDev(screen, mean, stddev);
  EXPECT_GT(stddev[0], 10.0) << "the screenshot is blank (uniform)";
  EXPECT_GT(cv::countNonZero(screen < 128), screen.total() / 200)
      << "hardly any dark pixel: no text rendered";
  // Kept for a person to look at when the test is run by hand.
  if (const char* keep = std::getenv("REHAB_KEEP_SCREENSHOT"))
    fs::copy_file(shot, keep, fs::copy_options::overwrite_existing);
}

TEST_F(BrowserTest, ProgressPageOverSeveralSessionsLoadsInHeadlessChromium) {
  ASSERT_EQ(run("sh -c 'command -v chromium' >/dev/null", 10), 0) << "chromium is not installed";
  const std::string bandai = kData + "/bandai-namco-2/";
  const std::string model = (dir_ / "model.yaml").string();
  ASSERT_EQ(run(quote(kBin) + " calibrate " + quote(bandai + "dataset-2_walk_normal_001.bvh") + " " +
                    quote(bandai + "dataset-2_walk_normal_002.bvh") + " " +
                    quote(bandai + "dataset-2_walk_active_001.bvh") + " -o " + quote(model) + " > " +
                    quote((dir_ / "calibrate.log").string()) + " 2>&1",
                120),
            0)
      << read_file(dir_ / "calibrate.log");
  const fs::path progress = dir_ / "progress";
  ASSERT_EQ(run(quote(kBin) + " report --model " + quote(model) + " --sessions " +
                    quote(bandai + "dataset-2_walk_normal_003.bvh") + " " +
                    quote(bandai + "dataset-2_walk_normal_004.bvh") + " " +
                    quote(bandai + "dataset-2_walk_elderly_001.bvh") + " -o " + quote(progress.string()) +
                    " > " + quote((dir_ / "progress.log").string()) + " 2>&1",
                120),
            0)
      << read_file(dir_ / "progress.log");
  const fs::path index = progress / "index.html";
  ASSERT_TRUE(fs::exists(index));
  expect_self_contained(read_file(index));
  const auto [parsed, images] = parsed_page(dir_, index, "progress");
  EXPECT_EQ(images, 1) << "the progress figure";
  EXPECT_EQ(parsed.find("could not be drawn"), std::string::npos);
  // One row per session, in the order given (trial files have no start time); stops n/a without a bag.
  const std::size_t a = parsed.find("walk_normal_003"), b = parsed.find("walk_normal_004"),
                    c = parsed.find("walk_elderly_001");
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(c, std::string::npos);
  EXPECT_LT(a, b);
  EXPECT_LT(b, c);
  EXPECT_NE(parsed.find("n/a"), std::string::npos);
  EXPECT_NE(parsed.find("(replay)"), std::string::npos);
}

// A self session (issue 15): the report of a blend of a self model with a population, and the comparison of
// the three on the next walk, both as Chromium parses them.
TEST_F(BrowserTest, SelfReportAndModelComparisonLoadInHeadlessChromium) {
  ASSERT_EQ(run("sh -c 'command -v chromium' >/dev/null", 10), 0) << "chromium is not installed";
  const std::string bandai = kData + "/bandai-namco-2/dataset-2_walk_";
  const std::string healthy = quote(bandai + "normal_001.bvh") + " " + quote(bandai + "normal_002.bvh") +
                              " " + quote(bandai + "normal_003.bvh");
  const std::string next = quote(bandai + "normal_004.bvh");
  const std::string pop = (dir_ / "population.yaml").string(), self = (dir_ / "self.yaml").string(),
                    blend = (dir_ / "blend.yaml").string();
  const std::string log = " >> " + quote((dir_ / "calibrate.log").string()) + " 2>&1";
  ASSERT_EQ(run(quote(kBin) + " calibrate " + quote(bandai + "active_001.bvh") + " " +
                    quote(bandai + "elderly_001.bvh") + " " + quote(bandai + "feminine_001.bvh") + " " +
                    quote(bandai + "youthful_001.bvh") + " -o " + quote(pop) + log,
                120),
            0)
      << read_file(dir_ / "calibrate.log");
  ASSERT_EQ(run(quote(kBin) + " calibrate --mirror " + healthy + " -o " + quote(self) + log, 120), 0)
      << read_file(dir_ / "calibrate.log");
  ASSERT_EQ(run(quote(kBin) + " calibrate --mirror " + healthy + " --prior " + quote(pop) + " -o " +
                    quote(blend) + log,
                120),
            0)
      << read_file(dir_ / "calibrate.log");

  const fs::path report = dir_ / "self-report";
  ASSERT_EQ(run(quote(kBin) + " report --model " + quote(blend) + " " + next + " -o " +
                    quote(report.string()) + log,
                120),
            0)
      << read_file(dir_ / "calibrate.log");
  expect_self_contained(read_file(report / "index.html"));
  const auto [page, images] = parsed_page(dir_, report / "index.html", "self");
  EXPECT_EQ(images, 9) << "the eight figures and 3s, the healthy leg mirrored beside the population";
  EXPECT_EQ(page.find("could not be drawn"), std::string::npos);
  const std::size_t self_section = page.find("Self calibration: which model will the rig use?");
  ASSERT_NE(self_section, std::string::npos) << page.substr(0, 500);
  EXPECT_LT(self_section, page.find("How do the modes rank against the baseline?"))
      << "the choice leads the page";
  EXPECT_NE(page.find("The rig will play the "), std::string::npos);
  EXPECT_NE(page.find("fig3s_self_reference.png"), std::string::npos);

  const fs::path compare = dir_ / "compare";
  ASSERT_EQ(run(quote(kBin) + " report --compare " + quote(pop) + " " + quote(self) + " " + quote(blend) +
                    " " + next + " -o " + quote(compare.string()) + log,
                120),
            0)
      << read_file(dir_ / "calibrate.log");
  expect_self_contained(read_file(compare / "index.html"));
  const auto [compared, compared_images] = parsed_page(dir_, compare / "index.html", "compare");
  EXPECT_EQ(compared_images, 1) << "the played curves against the measured leg";
  EXPECT_EQ(compared.find("could not be drawn"), std::string::npos);
  EXPECT_NE(compared.find("Which model plays these walks closest to the measured leg?"), std::string::npos)
      << compared.substr(0, 500);
  for (const char* pair :
       {"population - self per cycle", "population - blend per cycle", "self - blend per cycle"})
    EXPECT_NE(compared.find(pair), std::string::npos) << pair;
  EXPECT_NE(compared.find("<table id=\"compare_models\">"), std::string::npos);
  EXPECT_NE(compared.find("blend (" + blend + "): The rig will play "), std::string::npos);
}

TEST_F(BrowserTest, ProgressWithoutSessionsIsAClearError) {
  const std::string model = (dir_ / "model.yaml").string();
  ASSERT_EQ(run(quote(kBin) + " calibrate " + quote(kData + "/bandai-namco-2") + " -o " + quote(model) +
                    " > /dev/null 2>&1",
                120),
            0);
  const fs::path log = dir_ / "err.log";
  EXPECT_NE(run(quote(kBin) + " report --model " + quote(model) + " --sessions -o " +
                    quote((dir_ / "p").string()) + " > " + quote(log.string()) + " 2>&1",
                60),
            0);
  EXPECT_NE(read_file(log).find("--sessions"), std::string::npos) << read_file(log);
}

}  // namespace
