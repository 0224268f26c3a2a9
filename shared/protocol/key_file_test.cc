#include "shared/protocol/key_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace kestrel::protocol {
namespace {

class KeyFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/kestrel_key_test_XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    for (const std::string& f : files_) ::unlink(f.c_str());
    ::rmdir(dir_.c_str());
  }
  std::string Path(const std::string& name) {
    files_.push_back(dir_ + "/" + name);
    return files_.back();
  }
  // Writes a file with exactly this content and mode.
  std::string Write(const std::string& name, const std::string& content, mode_t mode = 0600) {
    const std::string path = Path(name);
    std::ofstream(path) << content;
    ::chmod(path.c_str(), mode);
    return path;
  }
  static std::string Read(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  std::string dir_;
  std::vector<std::string> files_;
};

const std::string kHex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";

TEST_F(KeyFileTest, CreatesA0600FileOf64HexDigits) {
  const std::string path = Path("link.key");
  ASSERT_EQ(CreateKeyFile(path), "");
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const std::string text = Read(path);
  ASSERT_EQ(text.size(), 65u);
  EXPECT_EQ(text.back(), '\n');
  for (size_t i = 0; i < 64; ++i) {
    EXPECT_TRUE(std::isxdigit(static_cast<unsigned char>(text[i]))) << i;
  }
}

TEST_F(KeyFileTest, RefusesToOverwrite) {
  const std::string path = Path("link.key");
  ASSERT_EQ(CreateKeyFile(path), "");
  const std::string before = Read(path);
  const std::string error = CreateKeyFile(path);
  EXPECT_NE(error, "");
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_EQ(Read(path), before);
}

TEST_F(KeyFileTest, ReportsAnUncreatablePath) {
  EXPECT_NE(CreateKeyFile(dir_ + "/no/such/dir/link.key"), "");
}

TEST_F(KeyFileTest, LoadsWhatItCreated) {
  const std::string path = Path("link.key");
  ASSERT_EQ(CreateKeyFile(path), "");
  Key key{};
  ASSERT_EQ(LoadKeyFile(path, &key), "");
  const std::string text = Read(path);
  for (size_t i = 0; i < key.size(); ++i) {
    EXPECT_EQ(key[i], std::stoi(text.substr(2 * i, 2), nullptr, 16)) << i;
  }
  // Two keys are never the same: they come from the system's random source.
  const std::string other = Path("other.key");
  ASSERT_EQ(CreateKeyFile(other), "");
  Key other_key{};
  ASSERT_EQ(LoadKeyFile(other, &other_key), "");
  EXPECT_NE(key, other_key);
}

TEST_F(KeyFileTest, LoadsKnownDigitsInEitherCaseWithOrWithoutNewline) {
  Key expected;
  for (size_t i = 0; i < expected.size(); ++i) expected[i] = static_cast<uint8_t>(i);
  std::string upper = kHex;
  for (char& c : upper) c = static_cast<char>(std::toupper(c));
  for (const std::string& content : {kHex, kHex + "\n", kHex + "\r\n", upper}) {
    Key key{};
    EXPECT_EQ(LoadKeyFile(Write("k" + std::to_string(files_.size()), content), &key), "");
    EXPECT_EQ(key, expected);
  }
}

TEST_F(KeyFileTest, RefusesGroupOrWorldReadableFiles) {
  for (mode_t mode : {0644, 0640, 0604, 0660}) {
    const std::string path = Write("open" + std::to_string(mode), kHex + "\n", mode);
    Key key{};
    const std::string error = LoadKeyFile(path, &key);
    EXPECT_NE(error.find("chmod 600"), std::string::npos) << error;
    EXPECT_NE(error.find(path), std::string::npos) << error;
  }
  Key key{};
  const std::string error = LoadKeyFile(Write("open", kHex, 0644), &key);
  EXPECT_NE(error.find("mode 644"), std::string::npos) << error;
}

TEST_F(KeyFileTest, RefusesWrongLength) {
  for (const std::string& content : {kHex.substr(0, 63), kHex + "0", std::string(), kHex + kHex}) {
    Key key{};
    const std::string error =
        LoadKeyFile(Write("len" + std::to_string(content.size()), content), &key);
    EXPECT_NE(error.find("64 hex digits"), std::string::npos) << error;
    EXPECT_NE(error.find("found " + std::to_string(content.size())), std::string::npos) << error;
  }
  Key key{};
  EXPECT_NE(LoadKeyFile(Write("spaced", kHex + " \n"), &key), "");
}

TEST_F(KeyFileTest, RefusesNonHexDigits) {
  for (size_t pos : {size_t{0}, size_t{11}, size_t{63}}) {
    std::string content = kHex;
    content[pos] = 'g';
    Key key{};
    const std::string error = LoadKeyFile(Write("bad" + std::to_string(pos), content), &key);
    EXPECT_NE(error.find("not a hex digit"), std::string::npos) << error;
    EXPECT_NE(error.find("character " + std::to_string(pos)), std::string::npos) << error;
  }
}

TEST_F(KeyFileTest, ReportsAMissingFile) {
  Key key{};
  const std::string error = LoadKeyFile(dir_ + "/missing.key", &key);
  EXPECT_NE(error.find("cannot read key file"), std::string::npos) << error;
}

}  // namespace
}  // namespace kestrel::protocol
