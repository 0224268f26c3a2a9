#include "shared/protocol/key_file.h"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace kestrel::protocol {
namespace {

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

Key GenerateKey() {
  if (sodium_init() < 0) std::abort();  // no entropy source: nothing secure can run
  Key key;
  randombytes_buf(key.data(), key.size());
  return key;
}

std::string CreateKeyFile(const std::string& path) {
  const Key key = GenerateKey();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) return "cannot create key file " + path + ": " + std::strerror(errno);
  std::string hex;
  static const char kDigits[] = "0123456789abcdef";
  for (uint8_t b : key) {
    hex.push_back(kDigits[b >> 4]);
    hex.push_back(kDigits[b & 15]);
  }
  hex.push_back('\n');
  const ssize_t written = ::write(fd, hex.data(), hex.size());
  ::fchmod(fd, 0600);  // the umask may have narrowed it further, never widened; make it exact
  ::close(fd);
  if (written != static_cast<ssize_t>(hex.size())) return "short write to key file " + path;
  return "";
}

std::string LoadKeyFile(const std::string& path, Key* key) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "cannot read key file " + path + ": " + std::strerror(errno);
  if ((st.st_mode & 077) != 0) {
    std::ostringstream msg;
    msg << "key file " << path << " is accessible by group or others (mode " << std::oct
        << (st.st_mode & 0777) << "); run chmod 600 " << path;
    return msg.str();
  }
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  if (text.size() != 64) {
    return "key file " + path + " must hold 64 hex digits, found " + std::to_string(text.size()) +
           " characters";
  }
  for (size_t i = 0; i < 32; ++i) {
    const int hi = HexValue(text[2 * i]);
    const int lo = HexValue(text[2 * i + 1]);
    if (hi < 0 || lo < 0) return "key file " + path + ": character " + std::to_string(2 * i + (hi < 0 ? 0 : 1)) + " is not a hex digit";
    (*key)[i] = static_cast<uint8_t>(hi << 4 | lo);
  }
  return "";
}

}  // namespace kestrel::protocol
