// Every saved input of every fuzz target (tests/fuzz/corpus/<target>/: the seeds, and each input a
// fuzzer found a bug with, kept after the fix) runs through its target under the normal build. An
// input is a regression when the target throws anything but a one-line rainflood error.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>

#include "core/error.hpp"
#include "fuzz_targets.hpp"

using namespace rainflood;

namespace rainflood::fuzz {
/// The target's name in ctest's list, not its bytes.
inline void PrintTo(const NamedTarget& t, std::ostream* os) { *os << t.name; }
}  // namespace rainflood::fuzz

namespace {

std::vector<std::filesystem::path> inputs_of(const std::string& target) {
  std::vector<std::filesystem::path> files;
  const auto folder = std::filesystem::path(RAINFLOOD_FUZZ_CORPUS_DIR) / target;
  if (std::filesystem::is_directory(folder))
    for (const auto& e : std::filesystem::directory_iterator(folder))
      if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

class Fuzz : public testing::TestWithParam<fuzz::NamedTarget> {};

}  // namespace

TEST_P(Fuzz, SavedInputsAreReadOrRefusedInOneLine) {
  const auto files = inputs_of(GetParam().name);
  ASSERT_GE(files.size(), 2u) << "tests/fuzz/corpus/" << GetParam().name << " holds no seeds";
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    try {
      GetParam().run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    } catch (const std::exception& e) {
      ADD_FAILURE() << f.filename().string() << ": " << e.what();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Targets, Fuzz, testing::ValuesIn(fuzz::all_targets()),
                         [](const testing::TestParamInfo<fuzz::NamedTarget>& i) { return std::string(i.param.name); });

TEST(FuzzHarness, AMessageOfTwoLinesOrNoneIsAFinding) {
  EXPECT_NO_THROW(fuzz::require_one_line("rain.hyetograph: 'a.csv' line 2: 'x'; expected a number"));
  EXPECT_THROW(fuzz::require_one_line("not a raster GDAL can open (line one\nline two)"), std::logic_error);
  EXPECT_THROW(fuzz::require_one_line(""), std::logic_error);
}
