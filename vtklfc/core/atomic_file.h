// Atomic output: every report, image and page-store file is written to a temporary name
// in the target's folder and renamed over the target only when complete, so a crash or a
// full disk never leaves a half-written file under the real name.
#pragma once

#include <cstdio>
#include <string>

namespace lfc {

/// A FILE* open on "<path>.tmp-<pid>-<n>"; commit() flushes, syncs and renames it to path.
/// Destroyed without commit(), it removes the temporary file.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::FILE* get() const { return file_; }
  const std::string& path() const { return path_; }
  /// Writes all of data; throws lfc::Error naming the file on a short write.
  void write(const void* data, std::size_t bytes);
  /// Flushes, fsyncs and renames over the target. Throws lfc::Error on failure.
  void commit();

 private:
  std::string path_;
  std::string temp_path_;
  std::FILE* file_ = nullptr;
};

/// Writes `text` to `path` atomically.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace lfc
