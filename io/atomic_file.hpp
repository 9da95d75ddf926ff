// A file written under a temporary name and renamed into place when complete, so that a crash or a
// full disk never leaves a file that looks complete but is not.
#pragma once
#include <cstdio>
#include <string>

namespace ngrid::io {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();  // removes the temporary file unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, std::size_t bytes);
  void write(const std::string& s) { write(s.data(), s.size()); }
  void commit();  // flush, fsync, rename; throws with the path and the reason on failure
  const std::string& tempPath() const { return tmp_; }

 private:
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  bool done_ = false;
};

// Throws unless `dir` exists (creating it if needed) and a file can be written there.
void ensureWritableDir(const std::string& dir);

}  // namespace ngrid::io
