// AtomicFile: temporary file beside the target, renamed on commit (atomic_file.hpp).
#include "kinfuse_core/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "kinfuse/errors.hpp"

namespace kinfuse::core {
namespace {

[[noreturn]] void io_fail(const std::filesystem::path& p, const std::string& what) {
  throw DataError("cannot " + what + " '" + p.string() + "': " + std::strerror(errno));
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  temp_ = target_;
  // The pid and this object's address make the name unique among the live writers of all
  // processes, without a process-wide counter.
  char unique[48];
  std::snprintf(unique, sizeof unique, ".tmp-%ld-%p", static_cast<long>(::getpid()),
                static_cast<const void*>(this));
  temp_ += unique;
  file_ = std::fopen(temp_.c_str(), "wb");
  if (!file_) io_fail(temp_, "create");
}

AtomicFile::~AtomicFile() {
  discard();
}

void AtomicFile::commit() {
  if (committed_) return;
  if (!file_) throw DataError("'" + target_.string() + "': output already discarded");
  const bool write_error = std::ferror(file_) != 0;
  const bool close_error = std::fclose(file_) != 0;
  file_ = nullptr;
  if (write_error || close_error) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
    io_fail(temp_, "write");
  }
  std::error_code ec;
  std::filesystem::rename(temp_, target_, ec);
  if (ec) {
    std::filesystem::remove(temp_, ec);
    throw DataError("cannot rename '" + temp_.string() + "' to '" + target_.string() +
                    "': " + ec.message());
  }
  committed_ = true;
}

void AtomicFile::discard() {
  if (committed_) return;
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
  }
  std::error_code ec;
  std::filesystem::remove(temp_, ec);
}

void write_text_file_atomic(const std::filesystem::path& path, std::string_view text) {
  AtomicFile file(path);
  if (std::fwrite(text.data(), 1, text.size(), file.stream()) != text.size()) {
    io_fail(file.temporary(), "write");
  }
  file.commit();
}

}  // namespace kinfuse::core
