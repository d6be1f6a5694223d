// The repository describes what needle is, not how it was made: no tracked file (README,
// docs, headers, sources, tests, bench labels) speaks of numbered periods or rounds of work, an
// earlier tree or binary, or what a value "was". History belongs in CHANGELOG.md, by version.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// Paths relative to the source tree that may speak of history: the changelog, and this test
// (which spells the patterns out).
bool Exempt(const std::string& path) {
  return path == "CHANGELOG.md" || path == "tests/cli/tracked_text_test.cpp";
}

// The tracked files: git's list in a checkout, else every file of the source tree outside
// build and output folders (a tree unpacked from an archive).
std::vector<std::string> TrackedFiles(const fs::path& root) {
  std::vector<std::string> files;
  const std::string command = "git -C '" + root.string() + "' ls-files -z 2>/dev/null";
  if (FILE* pipe = popen(command.c_str(), "r")) {
    std::string out;
    std::array<char, 65536> buffer;
    for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;)
      out.append(buffer.data(), n);
    if (pclose(pipe) == 0) {
      std::size_t begin = 0;
      for (std::size_t end; (end = out.find('\0', begin)) != std::string::npos; begin = end + 1) {
        files.push_back(out.substr(begin, end - begin));
      }
      if (!files.empty()) return files;
    }
  }
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory() && (name == ".git" || name == "out" || name.rfind("build", 0) == 0)) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file()) files.push_back(fs::relative(it->path(), root).string());
  }
  return files;
}

bool IsText(const std::string& content) { return content.find('\0') == std::string::npos; }

struct Pattern {
  const char* name;
  std::regex regex;
};

std::vector<Pattern> HistoryPatterns() {
  const auto flags = std::regex::icase | std::regex::ECMAScript;
  return {
      // The words are spelt in pieces so that this file does not match them itself.
      {"work period", std::regex(R"(\bses)"
                                 R"(sions?\b)",
                                 flags)},
      {"numbered work period", std::regex(R"(ses)"
                                          R"(sion-[0-9])",
                                          flags)},
      {"last tree", std::regex(R"(final)"
                               R"( tree)",
                               flags)},
      {"an earlier tree or binary",
       std::regex(R"(\b(earlier|previous|old|older) (binar(y|ies)|trees?)\b)", flags)},
      {"binary of an earlier",
       std::regex(R"(\bbinar(y|ies) of (an? |the )?(earlier|previous|last))", flags)},
      {"rounds of work", std::regex(R"(\b(rounds?|iterations?) of (this )?work\b)", flags)},
      {"than before", std::regex(R"(\bthan before\b)", flags)},
      {"was the default", std::regex(R"(\bwas (the|its|our) default\b)", flags)},
      {"(was X)", std::regex(R"(\(was [^)]*\))", flags)},
      {"this work / this tree",
       std::regex(R"(\b(at the start of this work|in this tree)\b)", flags)},
      {"used to be", std::regex(R"(\bused to be\b)", flags)},
  };
}

TEST(TrackedText, NoFileTellsTheHistoryOfItsMaking) {
  const fs::path root = NEEDLE_SOURCE_DIR;
  const std::vector<std::string> files = TrackedFiles(root);
  ASSERT_GT(files.size(), 50u) << "no source tree at " << root;
  const std::vector<Pattern> patterns = HistoryPatterns();
  std::size_t scanned = 0;
  std::vector<std::string> hits;
  for (const std::string& path : files) {
    if (Exempt(path)) continue;
    std::ifstream in(root / path, std::ios::binary);
    if (!in) continue;  // listed but absent (a deleted file not yet committed)
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string content = ss.str();
    if (!IsText(content)) continue;
    ++scanned;
    std::stringstream lines(content);
    std::size_t number = 0;
    for (std::string line; std::getline(lines, line);) {
      ++number;
      for (const Pattern& p : patterns) {
        if (std::regex_search(line, p.regex)) {
          hits.push_back(path + ":" + std::to_string(number) + " [" + p.name + "] " +
                         line.substr(0, 160));
        }
      }
    }
  }
  EXPECT_GT(scanned, 50u);
  std::string report;
  for (const auto& h : hits) report += h + "\n";
  EXPECT_TRUE(hits.empty()) << hits.size()
                            << " lines tell the project's history (CHANGELOG.md is the place):\n"
                            << report;
}

// The patterns find what they are meant to find, and leave ordinary uses of the same words.
TEST(TrackedText, PatternsCatchHistoryAndSpareOrdinaryText) {
  const std::vector<Pattern> patterns = HistoryPatterns();
  auto flagged = [&](const std::string& line) {
    for (const Pattern& p : patterns) {
      if (std::regex_search(line, p.regex)) return true;
    }
    return false;
  };
  for (const char* history :
       {"measured in ses"
        "sion 5",
        "Ses"
        "sions 5 to 9",
        "the ses"
        "sion-8 binary",
        "final"
        " tree",
        "the binary of an earlier round", "faster than before", "bounded steps (was the default)",
        "this was the default", "in this tree", "the old binary took 2 ms"}) {
    EXPECT_TRUE(flagged(history)) << history;
  }
  for (const char* ordinary :
       {"a binary PCD file", "the final round of FIRI", "before the search starts",
        "the default is 0.2 s", "binary_compressed", "roll the body before the gap",
        "the tree nearest the path"}) {
    EXPECT_FALSE(flagged(ordinary)) << ordinary;
  }
}

}  // namespace
