// Shared by the fuzz targets: the shipped configuration folder and a per-process scratch file.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

namespace kinfuse::fuzz {

/// The source tree's configs/ folder (compiled in by fuzz/CMakeLists.txt).
inline std::filesystem::path configs_dir() {
  return std::filesystem::path(KINFUSE_FUZZ_SOURCE_DIR) / "configs";
}

/// Puts `data` in this process's scratch file and returns a path to it; the readers under test
/// take paths, not buffers. The file is an anonymous in-memory file (memfd), so no disk I/O
/// slows the fuzzing; `suffix` is kept for readers that look at the name.
inline std::string scratch_file(const std::uint8_t* data, std::size_t size, const char* suffix) {
  static const int fd = ::memfd_create("kinfuse_fuzz", 0);
  if (fd < 0) std::abort();
  if (::ftruncate(fd, 0) != 0) std::abort();
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    if (n <= 0) std::abort();
    done += static_cast<std::size_t>(n);
  }
  (void)suffix;
  return "/proc/self/fd/" + std::to_string(fd);
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace kinfuse::fuzz
