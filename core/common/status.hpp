#pragma once
// Expected outcomes travel as values: an Error (code + human-readable detail) or a Result<T>.

#include <optional>
#include <string>
#include <utility>
#include <variant>

#include "core/common/check.hpp"

namespace splatmap {

/// Why an operation on external data did not succeed. Stable: counted on the status topic.
enum class ErrorCode {
  kMissingFile,       ///< a file named by the data does not exist
  kUnreadable,        ///< the file exists but cannot be read
  kCorruptImage,      ///< the image does not decode (bad or truncated PNG/JPEG)
  kWrongSize,         ///< image size differs from the camera's
  kBadDepthFormat,    ///< depth is not 16-bit single channel (e.g. 8-bit)
  kNonMonotonicTime,  ///< timestamp not after the previous frame's
  kMissingDepth,      ///< colour frame without a depth partner within tolerance
  kParseError,        ///< malformed text or binary file content
  kInvalidArgument,   ///< a value out of its allowed range
  kDeviceGone,        ///< a live device vanished
  kIoError,           ///< a write, socket or bus operation failed
  kCount              ///< number of codes (for counters)
};

/// Short stable name of a code, e.g. "corrupt_image".
const char* error_code_name(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kInvalidArgument;
  std::string detail;  ///< what and where, e.g. "rgb/1.png: not a PNG/JPEG image"

  std::string to_string() const { return std::string(error_code_name(code)) + ": " + detail; }
};

/// Either a value or an Error. Small on purpose: `if (!r) return r.error(); use(*r);`.
template <class T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  const T& value() const& {
    SPLATMAP_CHECK(ok(), "Result::value() on an error");
    return std::get<0>(v_);
  }
  T& value() & {
    SPLATMAP_CHECK(ok(), "Result::value() on an error");
    return std::get<0>(v_);
  }
  T&& value() && {
    SPLATMAP_CHECK(ok(), "Result::value() on an error");
    return std::get<0>(std::move(v_));
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  const Error& error() const {
    SPLATMAP_CHECK(!ok(), "Result::error() on a value");
    return std::get<1>(v_);
  }

 private:
  std::variant<T, Error> v_;
};

/// Result of an operation with no value: empty optional means success.
using Status = std::optional<Error>;

}  // namespace splatmap
