#pragma once
// Files for tests: the shipped resources by path, and temporary files with given content.

#include <string>

namespace kestrel::testing {

// Returns the path of a file in the source tree, e.g. SourcePath("resources/worlds/room.yaml").
// The tree is $KESTREL_SOURCE_DIR (ctest sets it), else the current directory.
std::string SourcePath(const std::string& relative);

// Writes text to a new temporary file whose name ends in suffix and returns its path.
std::string WriteTempFile(const std::string& text, const std::string& suffix = ".yaml");

}  // namespace kestrel::testing
