// The suite's one file writer: a whole new file or the old one, never half of either, and no
// temporary left behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "agsp_msgs/atomic_file.h"

namespace fs = std::filesystem;

namespace {

std::string freshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("agsp_atomic_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream o;
  o << in.rdbuf();
  return o.str();
}

}  // namespace

TEST(AtomicFile, WritesAndReplacesWholeFiles) {
  const std::string path = freshDir("write") + "/a.bin";
  const std::string first("one\0two", 7);  // binary-safe
  agsp::files::writeFileAtomically(path, first);
  EXPECT_EQ(readAll(path), first);
  agsp::files::writeFileAtomically(path, "second");
  EXPECT_EQ(readAll(path), "second");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(AtomicFile, AFailedWriteKeepsTheOldFileAndNamesThePath) {
  const std::string dir = freshDir("fail");
  // The target is a directory: the rename fails after the temporary was written and synced.
  const std::string blocked = dir + "/blocked";
  fs::create_directories(blocked + "/inside");
  try {
    agsp::files::writeFileAtomically(blocked, "bytes");
    ADD_FAILURE() << "writing over a non-empty directory succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(blocked), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(blocked + "/inside"));
  EXPECT_FALSE(fs::exists(blocked + ".tmp"));
  // A directory that does not exist: nothing can be opened, the error names the file.
  EXPECT_THROW(agsp::files::writeFileAtomically(dir + "/missing/a.bin", "x"), std::runtime_error);
  EXPECT_FALSE(fs::exists(dir + "/missing"));
}

TEST(AtomicFile, SyncsFilesAndDirectoriesOrSaysWhich) {
  const std::string dir = freshDir("sync");
  agsp::files::writeFileAtomically(dir + "/a", "x");
  EXPECT_NO_THROW(agsp::files::syncPath(dir + "/a"));
  EXPECT_NO_THROW(agsp::files::syncPath(dir, true));
  try {
    agsp::files::syncPath(dir + "/absent");
    ADD_FAILURE() << "a missing file was synced";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/absent"), std::string::npos) << e.what();
  }
  EXPECT_EQ(agsp::files::parentDirectory("a.bin"), ".");
  EXPECT_EQ(agsp::files::parentDirectory("/a.bin"), "/");
  EXPECT_EQ(agsp::files::parentDirectory("run/best/policy.pt"), "run/best");
}
