#include "semesh/util/atomic_file.hpp"

#include <unistd.h>

#include <boost/filesystem.hpp>

#include "semesh/errors.hpp"

namespace semesh {

namespace fs = boost::filesystem;

std::string AtomicFile::temporaryFor(const std::string& path) {
  // Hidden, beside the target, named by the process: two writers never share one.
  const fs::path p(path);
  const fs::path tmp = p.parent_path() / ("." + p.filename().string() + ".partial-" + std::to_string(::getpid()));
  boost::system::error_code ec;
  fs::remove(tmp, ec);  // a leftover, or a symlink someone put there: gone, not followed
  return tmp.string();
}

void AtomicFile::commitWritten(const std::string& temporary, const std::string& path) {
  boost::system::error_code ec;
  fs::rename(temporary, path, ec);  // replaces a symlink at `path`, does not follow it
  if (ec) {
    fs::remove(temporary, ec);
    throw DataError(path, "cannot be put in place: " + ec.message());
  }
}

AtomicFile::AtomicFile(std::string path, bool binary) : path_(std::move(path)), tmp_(temporaryFor(path_)) {
  out_.open(tmp_, binary ? std::ios::out | std::ios::trunc | std::ios::binary : std::ios::out | std::ios::trunc);
  if (!out_) throw DataError(path_, "cannot be written (is the folder there and writable?)");
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  out_.close();
  boost::system::error_code ec;
  fs::remove(tmp_, ec);
}

void AtomicFile::commit() {
  out_.flush();
  out_.close();
  if (!out_) {
    boost::system::error_code ec;
    fs::remove(tmp_, ec);
    committed_ = true;  // nothing left to remove
    throw DataError(path_, "writing failed (disk full?); the previous file, if any, is untouched");
  }
  committed_ = true;
  commitWritten(tmp_, path_);
}

void writeFileAtomically(const std::string& path, const std::string& text) {
  AtomicFile f(path, false);
  f.stream() << text;
  f.commit();
}

}  // namespace semesh
