// The static-file resolver: hostile request paths refused, files under the web root served, and
// for random paths nothing opened outside the root.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <random>

#include "core/test_support.h"
#include "splatcast/server/static_files.h"

namespace splatcast::server {
namespace {

namespace fs = std::filesystem;

// A web root with a page, a subfolder, a folder without index.html, a hidden file, a symlink
// pointing outside and one pointing inside; and a secret beside the root.
struct WebRoot {
  fs::path base, root;
  WebRoot() {
    base = test::temp_dir("static-files");
    root = base / "www";
    fs::create_directories(root / "src");
    fs::create_directories(root / "empty");
    fs::create_directories(root / "ünïcode");
    std::ofstream(root / "index.html") << "<!doctype html>index";
    std::ofstream(root / "app.js") << "app";
    std::ofstream(root / "src" / "index.html") << "src index";
    std::ofstream(root / "src" / "mod.js") << "mod";
    std::ofstream(root / "ünïcode" / "fïle.txt") << "utf8";
    std::ofstream(root / "100%.txt") << "percent";
    std::ofstream(root / "%2e%2e") << "looks encoded";
    std::ofstream(root / ".env") << "SECRET=1";
    std::ofstream(base / "secret.txt") << "the token secret";
    fs::create_symlink(base / "secret.txt", root / "leak.txt");
    fs::create_symlink("/etc", root / "etc");
    fs::create_symlink(root / "app.js", root / "alias.js");
  }
};

const WebRoot& web_root() {
  static WebRoot w;
  return w;
}

StaticFiles files() {
  auto f = StaticFiles::open(web_root().root);
  EXPECT_TRUE(f) << f.message();
  return std::move(f).value();
}

std::string read_all(int fd) {
  std::string out;
  char buf[256];
  ssize_t n;
  while ((n = ::pread(fd, buf, sizeof(buf), static_cast<off_t>(out.size()))) > 0) out.append(buf, static_cast<size_t>(n));
  return out;
}

TEST(StaticFiles, ServesFilesUnderTheRoot) {
  const auto f = files();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"/", "<!doctype html>index"}, {"/index.html", "<!doctype html>index"}, {"/app.js", "app"},
      {"/src/", "src index"},        {"/src", "src index"},                   {"/src/mod.js", "mod"},
      {"/%73rc/mod.js", "mod"},      {"/alias.js", "app"},  // a symlink that stays inside
      {"/%C3%BCn%C3%AFcode/f%C3%AFle.txt", "utf8"},
      {"/100%25.txt", "percent"},  // a '%' of the name, asked by its encoding
  };
  for (const auto& [path, content] : cases) {
    auto r = f.resolve(path);
    ASSERT_TRUE(std::holds_alternative<StaticFile>(r)) << path << ": " << std::get<StaticRefusal>(r).reason;
    const auto& file = std::get<StaticFile>(r);
    EXPECT_EQ(read_all(file.fd()), content) << path;
    EXPECT_EQ(file.size(), content.size()) << path;
    EXPECT_TRUE(f.contains(file.path())) << path;
  }
}

TEST(StaticFiles, RefusesHostilePaths) {
  const auto f = files();
  const std::string long_path = "/" + std::string(2000, 'a');
  const std::string deep_path = [] {
    std::string p;
    for (int i = 0; i < 40; ++i) p += "/d";
    return p;
  }();
  struct Case {
    std::string path;
    int status;
  };
  const std::vector<Case> cases = {
      {"//etc/passwd", 400},                 // the reported hole: an absolute path replaced the root
      {"///etc/passwd", 400},
      {"/..", 400},
      {"/../etc/passwd", 400},
      {"/src/../../etc/passwd", 400},
      {"/./index.html", 400},
      {"/src/./mod.js", 400},
      {"/src//mod.js", 400},
      {"/%2e%2e/etc/passwd", 400},           // encoded dot segments
      {"/%2E%2E/%2E%2E/etc/passwd", 400},
      {"/.%2e/secret.txt", 400},
      {"/%2e/index.html", 400},
      {"/..%2fsecret.txt", 400},             // encoded slashes
      {"/src%2f..%2f..%2fsecret.txt", 400},
      {"/%2fetc%2fpasswd", 400},
      {"/%252e%252e/secret.txt", 400},       // double encoding
      {"/%25%32%65%25%32%65/secret.txt", 400},
      {"/%252e%252e", 400},                  // a file named like an escape is not reached by one more encoding
      {"/index.html%00.js", 400},            // NUL
      {std::string("/index.html\0.js", 15), 400},
      {"/..\\secret.txt", 400},              // backslash
      {"/%5c..%5csecret.txt", 400},
      {"/src\\..\\..\\secret.txt", 400},
      {"/%0aindex.html", 400},               // control characters
      {"/index.html%7f", 400},
      {"/%c0%ae%c0%ae/secret.txt", 400},     // overlong UTF-8 dots
      {"/%e0%80%ae/x", 400},
      {"/%ed%a0%80", 400},                   // a surrogate
      {"/%ff%fe", 400},                      // not UTF-8 at all
      {"/%zz", 400},                         // malformed escapes
      {"/abc%", 400},
      {"/abc%4", 400},
      {"/.env", 400},                        // hidden files
      {"/%2eenv", 400},
      {"etc/passwd", 400},                   // not starting with '/'
      {"", 400},
      {long_path, 400},                      // too long
      {deep_path, 400},                      // too deep
      {"/leak.txt", 404},                    // a symlink inside the root that points outside
      {"/etc/passwd", 404},                  // through a symlinked directory
      {"/etc/", 404},
      {"/empty/", 404},                      // a directory without index.html
      {"/empty", 404},
      {"/no-such-file.js", 404},
  };
  ASSERT_GE(cases.size(), 30u);
  for (const auto& c : cases) {
    auto r = f.resolve(c.path);
    ASSERT_TRUE(std::holds_alternative<StaticRefusal>(r)) << "served: " << c.path;
    const auto& refusal = std::get<StaticRefusal>(r);
    EXPECT_EQ(refusal.status, c.status) << c.path << ": " << refusal.reason;
    EXPECT_FALSE(refusal.reason.empty()) << c.path;
    EXPECT_EQ(refusal.reason.find("secret"), std::string::npos) << "a refusal names what lies outside: " << refusal.reason;
  }
}

TEST(StaticFiles, SegmentDecoding) {
  EXPECT_EQ(*decode_path_segment("a%20b"), "a b");
  EXPECT_EQ(*decode_path_segment("%41%62c"), "Abc");
  EXPECT_FALSE(decode_path_segment(""));
  EXPECT_FALSE(decode_path_segment("%2E"));
  EXPECT_FALSE(decode_path_segment(std::string(256, 'x')));
  EXPECT_TRUE(decode_path_segment(std::string(255, 'x')));
  EXPECT_TRUE(valid_utf8("plain"));
  EXPECT_TRUE(valid_utf8("\xc3\xbc\xe2\x82\xac\xf0\x9f\x98\x80"));  // ü € 😀
  EXPECT_FALSE(valid_utf8("\xc0\xaf"));                            // overlong '/'
  EXPECT_FALSE(valid_utf8("\xf4\x90\x80\x80"));                    // past U+10FFFF
  EXPECT_FALSE(valid_utf8("\xe2\x82"));                            // truncated
}

// The property the fuzz target also checks: whatever the request path, a file that is opened
// lies under the canonical web root.
TEST(StaticFiles, RandomPathsNeverOpenAnythingOutsideTheRoot) {
  const auto f = files();
  const std::vector<std::string> pieces = {"/", "..", ".", "%2e", "%2E", "%2f", "%2F", "%5c", "\\", "%00", "%25", "src",
                                           "etc", "passwd", "leak.txt", "alias.js", "index.html", "app.js", "empty",
                                           "%c0%ae", "%", "a", "//", "ünïcode", "f%C3%AFle.txt", ".env", "%2e%2e"};
  std::mt19937 rng(1234);
  size_t served = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string path = "/";
    const int n = static_cast<int>(rng() % 7);
    for (int k = 0; k < n; ++k) path += pieces[rng() % pieces.size()];
    auto r = f.resolve(path);
    if (auto* file = std::get_if<StaticFile>(&r)) {
      ++served;
      char link[64];
      std::snprintf(link, sizeof(link), "/proc/self/fd/%d", file->fd());
      const fs::path opened = fs::read_symlink(link);
      ASSERT_TRUE(f.contains(opened)) << path << " opened " << opened;
      ASSERT_NE(read_all(file->fd()), "the token secret") << path;
    }
  }
  EXPECT_GT(served, 100u);  // the generator does reach real files
}

TEST(StaticFiles, RootMustBeADirectory) {
  EXPECT_FALSE(StaticFiles::open(web_root().base / "no-such-dir"));
  EXPECT_FALSE(StaticFiles::open(web_root().root / "app.js"));
}

}  // namespace
}  // namespace splatcast::server
