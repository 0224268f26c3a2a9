#pragma once
// The link's 32-byte pre-shared key and its file: 64 hex digits, created with mode 0600.

#include <array>
#include <cstdint>
#include <string>

namespace kestrel::protocol {

using Key = std::array<uint8_t, 32>;

// Generates a fresh random key.
Key GenerateKey();

// Writes a new random key to path with mode 0600; refuses to overwrite an existing file.
// Returns an empty string on success, otherwise what went wrong.
std::string CreateKeyFile(const std::string& path);

// Reads a key file into key. Refuses files readable by group or others, and anything that is not
// exactly 64 hex digits (plus an optional newline). Returns an empty string on success.
std::string LoadKeyFile(const std::string& path, Key* key);

}  // namespace kestrel::protocol
