// The rig protocol's key files (hardware/rig_key.h): 64 hex digits, private (mode
// 0600), never the all-zero key; every refusal names --key-file, the path and why;
// --gen-key's file loads back and is never written over.
#include "hardware/rig_key.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <string>

namespace flexlab {
namespace test_rig_key {

namespace fs = std::filesystem;

const std::string kHex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";

struct TempDir {
  fs::path dir = fs::temp_directory_path() / ("flexlab_rig_key_" + std::to_string(::getpid()) + "_" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempDir() { fs::create_directories(dir); }
  ~TempDir() { fs::remove_all(dir); }
  std::string write(const std::string& name, const std::string& text, mode_t mode = 0600) const {
    const std::string p = (dir / name).string();
    std::ofstream(p) << text;
    ::chmod(p.c_str(), mode);
    return p;
  }
};

// The message of the std::invalid_argument that f throws ("" if none).
template <class F>
std::string refusal(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(RigKey, LoadsSixtyFourHexDigitsWithWhitespaceAnywhere) {
  TempDir t;
  const RigKey k = load_rig_key(t.write("key", kHex + "\n"));
  for (std::size_t i = 0; i < kRigKeyBytes; ++i) EXPECT_EQ(k.bytes[i], i) << i;
  EXPECT_EQ(rig_key_hex(k), kHex);
  std::string spaced = "  ";
  for (std::size_t i = 0; i < kHex.size(); ++i) {
    spaced += static_cast<char>(std::toupper(kHex[i]));
    if (i % 8 == 7) spaced += "\r\n\t";
  }
  EXPECT_EQ(load_rig_key(t.write("spaced", spaced, 0400)), k);
  EXPECT_FALSE(is_insecure(k));
  EXPECT_TRUE(is_insecure(insecure_rig_key()));
}

TEST(RigKey, RefusesWhatIsNotAPrivateKeyFile) {
  TempDir t;
  const std::string missing = (t.dir / "missing").string();
  std::string m = refusal([&] { load_rig_key(missing); });
  EXPECT_EQ(m.rfind("--key-file: " + missing + ": ", 0), 0u) << m;
  EXPECT_NE(m.find("No such file"), std::string::npos) << m;

  const std::string open = t.write("open", kHex, 0644);
  m = refusal([&] { load_rig_key(open); });
  EXPECT_EQ(m.rfind("--key-file: " + open + ": ", 0), 0u) << m;
  EXPECT_NE(m.find("mode 0644"), std::string::npos) << m;
  EXPECT_NE(m.find("chmod 600"), std::string::npos) << m;
  EXPECT_NE(refusal([&] { load_rig_key(t.write("group_w", kHex, 0620)); }), "");

  m = refusal([&] { load_rig_key(t.write("short", kHex.substr(0, 62))); });
  EXPECT_NE(m.find("expected 64 hex digits"), std::string::npos) << m;
  EXPECT_NE(m.find("found 62"), std::string::npos) << m;
  m = refusal([&] { load_rig_key(t.write("long", kHex + "00")); });
  EXPECT_NE(m.find("found 66"), std::string::npos) << m;
  m = refusal([&] { load_rig_key(t.write("not_hex", kHex.substr(0, 63) + "g")); });
  EXPECT_NE(m.find("not a hex digit"), std::string::npos) << m;
  m = refusal([&] { load_rig_key(t.write("zero", std::string(64, '0'))); });
  EXPECT_NE(m.find("all-zero"), std::string::npos) << m;
  m = refusal([&] { load_rig_key(t.dir.string()); });
  EXPECT_EQ(m.rfind("--key-file: ", 0), 0u) << m;
  const std::string link = (t.dir / "link").string();
  fs::create_symlink(t.write("target", kHex), link);
  m = refusal([&] { load_rig_key(link); });
  EXPECT_NE(m.find("symbolic link"), std::string::npos) << m;
}

TEST(RigKey, GenKeyWritesAPrivateFreshKeyAndNeverOverwrites) {
  TempDir t;
  const std::string p = (t.dir / "gen.key").string();
  const RigKey k = write_new_rig_key(p);
  struct stat st {};
  ASSERT_EQ(::stat(p.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(load_rig_key(p), k);
  EXPECT_FALSE(is_insecure(k));
  const std::string m = refusal([&] { write_new_rig_key(p); });
  EXPECT_NE(m.find("--gen-key: " + p + ": exists"), std::string::npos) << m;
  EXPECT_EQ(load_rig_key(p), k);  // untouched
  EXPECT_NE(write_new_rig_key((t.dir / "other.key").string()), k);
}

}  // namespace test_rig_key
}  // namespace flexlab
