#include "shared/testing/test_files.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <vector>

namespace kestrel::testing {

std::string SourcePath(const std::string& relative) {
  const char* dir = std::getenv("KESTREL_SOURCE_DIR");
  return std::string(dir ? dir : ".") + "/" + relative;
}

std::string WriteTempFile(const std::string& text, const std::string& suffix) {
  std::string pattern = "/tmp/kestrel_test_XXXXXX" + suffix;
  std::vector<char> path(pattern.begin(), pattern.end());
  path.push_back('\0');
  const int fd = mkstemps(path.data(), static_cast<int>(suffix.size()));
  if (fd < 0) return "";
  close(fd);
  std::ofstream(path.data()) << text;
  return path.data();
}

}  // namespace kestrel::testing
