#include "service/io/file_io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace splatmap {
namespace {

Error io_error(const std::filesystem::path& path, const char* what) {
  return Error{ErrorCode::kUnreadable, path.string() + ": " + what + ": " + std::strerror(errno)};
}

}  // namespace

Status write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  if (ec) return Error{ErrorCode::kUnreadable, path.parent_path().string() + ": " + ec.message()};
  const std::filesystem::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return io_error(tmp, "open");
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      Error e = io_error(tmp, "write");
      ::close(fd);
      ::unlink(tmp.c_str());
      return e;
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    Error e = io_error(tmp, "fsync/close");
    ::unlink(tmp.c_str());
    return e;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    Error e = io_error(path, "rename");
    ::unlink(tmp.c_str());
    return e;
  }
  return std::nullopt;
}

Result<Trajectory> read_tum_trajectory_file(const std::filesystem::path& path) {
  auto text = read_file_text(path);
  if (!text) return text.error();
  auto traj = parse_tum_trajectory(*text);
  if (!traj) return Error{traj.error().code, path.string() + ": " + traj.error().detail};
  return traj;
}

Status write_tum_trajectory_file(const std::filesystem::path& path, const Trajectory& trajectory) {
  return write_file_atomic(path, format_tum_trajectory(trajectory));
}

}  // namespace splatmap
