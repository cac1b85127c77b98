// Every file in tests/bad_diagrams/ is a bad diagram paired with the errors it must
// produce (NAME.err, one expected line fragment per line): `blocksim check` exits 2 and
// prints each of them (a line "N problem(s)" checks the count).
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "app/commands.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> bad_diagrams() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(source_path("tests/bad_diagrams")))
    if (e.path().extension() == ".json") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(BadDiagrams, ThereAreAtLeastFortyAndEachHasItsExpectedErrors) {
  const auto files = bad_diagrams();
  EXPECT_GE(files.size(), 40u);
  for (const auto& f : files) EXPECT_TRUE(fs::exists(fs::path(f).replace_extension(".err"))) << f;
}

class BadDiagram : public ::testing::TestWithParam<fs::path> {};

TEST_P(BadDiagram, CheckReportsTheExpectedErrorsWithExitCode2) {
  const fs::path file = GetParam();
  const std::string path = file.string();
  const char* argv[] = {"blocksim", "check", path.c_str()};
  std::ostringstream out, err;
  const int rc = blocksim_main(3, argv, out, err);
  EXPECT_EQ(rc, 2) << err.str();
  std::ifstream expected(fs::path(file).replace_extension(".err"));
  int lines = 0;
  for (std::string line; std::getline(expected, line);) {
    if (line.empty()) continue;
    ++lines;
    // "3:1: ..." follows the file name directly; a JSON path, a message or the count of
    // problems ("1 problem(s)": each said once) after ": ".
    const bool position = std::regex_search(line, std::regex("^[0-9]+:[0-9]+:"));
    EXPECT_THAT(err.str(), ::testing::HasSubstr(path + (position ? ":" : ": ") + line)) << file;
  }
  EXPECT_GT(lines, 0) << "no expected error for " << file;
  EXPECT_EQ(out.str(), "");
}

INSTANTIATE_TEST_SUITE_P(Files, BadDiagram, ::testing::ValuesIn(bad_diagrams()),
                         [](const auto& info) { return info.param.stem().string(); });

}  // namespace
}  // namespace blocksim::testing
