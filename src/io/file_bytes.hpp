#pragma once
// Internal helpers of the io stage: whole-file reads and header-line parsing.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "needle/io/io_error.hpp"

namespace needle::io_internal {

// Files larger than this are refused rather than read into memory (16 GiB).
inline constexpr std::uint64_t kMaxFileBytes = std::uint64_t{1} << 34;

// The whole file as bytes; IoError if it cannot be opened or read.
std::string ReadFileBytes(const std::string& path);

// Splits on spaces and tabs (no allocation beyond the returned views).
std::vector<std::string_view> SplitWords(std::string_view line);

// The line starting at `*pos` (without "\n" or "\r\n"); advances *pos past the newline.
// Returns false at the end of the data.
bool NextLine(std::string_view data, std::size_t* pos, std::string_view* line);

// Parses a whole token as a number; false if the token is not entirely a number.
bool ParseDouble(std::string_view token, double* value);
bool ParseUint64(std::string_view token, std::uint64_t* value);

// a * b, or false on overflow.
bool CheckedMul(std::uint64_t a, std::uint64_t b, std::uint64_t* out);

[[noreturn]] void Fail(const std::string& path, const std::string& problem);

}  // namespace needle::io_internal
