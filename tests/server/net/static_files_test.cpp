// StaticFiles on a real temporary directory: files inside the root are served, and a symbolic
// link inside the root that leads outside it is refused (its real path is checked, as realpath
// gives it), whether it names a file or a directory.
#include "net/static_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace embody::server {
namespace {

namespace fs = std::filesystem;

class StaticFilesTest : public ::testing::Test {
 protected:
  StaticFilesTest() {
    base_ = fs::temp_directory_path() /
            ("embody-static-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(base_);
    fs::create_directories(base_ / "root" / "assets");
    fs::create_directories(base_ / "outside");
    write(base_ / "root" / "index.html", "<p>viewer</p>");
    write(base_ / "root" / "assets" / "app.js", "let a = 1;");
    write(base_ / "outside" / "secret.txt", "secret");
  }
  ~StaticFilesTest() override { fs::remove_all(base_); }

  static void write(const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
  }
  StaticFileStatus load(std::string_view target) {
    out_ = {};
    return StaticFiles((base_ / "root").string()).load(target, out_);
  }

  fs::path base_;
  StaticFile out_;
};

TEST_F(StaticFilesTest, ServesFilesInsideTheRoot) {
  EXPECT_EQ(load("/"), StaticFileStatus::kOk);
  EXPECT_EQ(out_.body, "<p>viewer</p>");
  EXPECT_EQ(load("/assets/app.js"), StaticFileStatus::kOk);
  EXPECT_EQ(out_.content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(load("/missing.js"), StaticFileStatus::kNotFound);
}

TEST_F(StaticFilesTest, RefusesASymlinkToAFileOutsideTheRoot) {
  fs::create_symlink(base_ / "outside" / "secret.txt", base_ / "root" / "leak.txt");
  EXPECT_EQ(load("/leak.txt"), StaticFileStatus::kOutsideRoot);
  EXPECT_TRUE(out_.body.empty());
}

TEST_F(StaticFilesTest, RefusesASymlinkToADirectoryOutsideTheRoot) {
  fs::create_symlink(base_ / "outside", base_ / "root" / "out");
  EXPECT_EQ(load("/out/secret.txt"), StaticFileStatus::kOutsideRoot);
  EXPECT_TRUE(out_.body.empty());
}

TEST_F(StaticFilesTest, RefusesARelativeSymlinkThatClimbsOut) {
  fs::create_symlink("../../outside/secret.txt", base_ / "root" / "assets" / "up.txt");
  EXPECT_EQ(load("/assets/up.txt"), StaticFileStatus::kOutsideRoot);
}

// A root whose sibling shares its name as a prefix ("root" and "root-2") is still outside.
TEST_F(StaticFilesTest, ASiblingWithTheRootsNameAsPrefixIsOutside) {
  fs::create_directories(base_ / "root-2");
  write(base_ / "root-2" / "x.txt", "x");
  fs::create_symlink(base_ / "root-2" / "x.txt", base_ / "root" / "x.txt");
  EXPECT_EQ(load("/x.txt"), StaticFileStatus::kOutsideRoot);
}

TEST_F(StaticFilesTest, ASymlinkThatStaysInsideTheRootIsServed) {
  fs::create_symlink(base_ / "root" / "assets" / "app.js", base_ / "root" / "latest.js");
  EXPECT_EQ(load("/latest.js"), StaticFileStatus::kOk);
  EXPECT_EQ(out_.body, "let a = 1;");
}

TEST_F(StaticFilesTest, ARootThatIsItselfASymlinkServesItsTarget) {
  fs::create_symlink(base_ / "root", base_ / "current");
  StaticFile out;
  EXPECT_EQ(StaticFiles((base_ / "current").string()).load("/index.html", out),
            StaticFileStatus::kOk);
  EXPECT_EQ(out.body, "<p>viewer</p>");
}

TEST_F(StaticFilesTest, RefusesEscapesInTheRequestPath) {
  EXPECT_EQ(load("/../outside/secret.txt"), StaticFileStatus::kBadPath);
  EXPECT_EQ(load("/%2e%2e/outside/secret.txt"), StaticFileStatus::kBadPath);
  EXPECT_EQ(load("/assets\\app.js"), StaticFileStatus::kBadPath);
}

}  // namespace
}  // namespace embody::server
