// Output files that are written completely or not at all: written under a temporary name beside
// the target and renamed onto it only on commit() (data-format.md: "a run that fails leaves no
// truncated output behind"). Every writer in core/src/io writes through it.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string_view>

namespace kinfuse::core {

/// A file written under a temporary name and renamed onto `target` on commit().
class AtomicFile {
 public:
  /// Creates `<target>.tmp-<pid>-<object address>` in the target's directory; throws DataError
  /// naming the path if it cannot.
  explicit AtomicFile(std::filesystem::path target);
  /// Removes the temporary file unless committed.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// The open stream (buffered C stdio).
  std::FILE* stream() { return file_; }
  /// Flushes, closes and renames onto the target; throws DataError on any I/O failure.
  void commit();
  /// Closes and removes the temporary file (idempotent).
  void discard();
  /// The final path.
  const std::filesystem::path& target() const { return target_; }
  /// The temporary path.
  const std::filesystem::path& temporary() const { return temp_; }

 private:
  std::filesystem::path target_, temp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

/// Writes `text` to `path` through an AtomicFile. Throws DataError naming the file.
void write_text_file_atomic(const std::filesystem::path& path, std::string_view text);

}  // namespace kinfuse::core
