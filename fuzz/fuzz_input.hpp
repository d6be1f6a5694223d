#pragma once
// The fuzzer's input as text, or as a file for the readers that take a path (one file per
// process, rewritten for every input).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace needle::fuzz {

inline std::string Text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

inline std::string WriteInput(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("needle_fuzz_" + std::to_string(getpid()) + extension))
                               .string();
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) __builtin_trap();  // the harness itself is broken
  if (size > 0 && std::fwrite(data, 1, size, file) != size) __builtin_trap();
  std::fclose(file);
  return path;
}

}  // namespace needle::fuzz
