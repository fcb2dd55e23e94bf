#include "drivers/file_read.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

namespace splatmap {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

template <class Container>
Status read_all(const std::filesystem::path& path, Container& out) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) {
    return Error{ErrorCode::kUnreadable, path.string() + ": " + ec.message()};  // e.g. EACCES
  }
  if (!std::filesystem::exists(status)) {
    return Error{ErrorCode::kMissingFile, path.string() + ": no such file"};
  }
  if (!std::filesystem::is_regular_file(status)) {
    return Error{ErrorCode::kUnreadable, path.string() + ": not a regular file"};
  }
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) return Error{ErrorCode::kUnreadable, path.string() + ": " + std::strerror(errno)};
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return Error{ErrorCode::kUnreadable, path.string() + ": " + ec.message()};
  out.resize(static_cast<size_t>(size));
  const size_t got = std::fread(out.data(), 1, out.size(), file.get());
  if (got != out.size() || std::ferror(file.get())) {
    return Error{ErrorCode::kUnreadable, path.string() + ": read failed"};
  }
  return std::nullopt;
}

}  // namespace

Status read_file_bytes(const std::filesystem::path& path, std::vector<uint8_t>& bytes) {
  return read_all(path, bytes);
}

Result<std::string> read_file_text(const std::filesystem::path& path) {
  std::string text;
  if (Status s = read_all(path, text)) return *s;
  return text;
}

}  // namespace splatmap
