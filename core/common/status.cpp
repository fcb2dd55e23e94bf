#include "core/common/status.hpp"

namespace splatmap {

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kMissingFile:
      return "missing_file";
    case ErrorCode::kUnreadable:
      return "unreadable";
    case ErrorCode::kCorruptImage:
      return "corrupt_image";
    case ErrorCode::kWrongSize:
      return "wrong_size";
    case ErrorCode::kBadDepthFormat:
      return "bad_depth_format";
    case ErrorCode::kNonMonotonicTime:
      return "non_monotonic_time";
    case ErrorCode::kMissingDepth:
      return "missing_depth";
    case ErrorCode::kParseError:
      return "parse_error";
    case ErrorCode::kInvalidArgument:
      return "invalid_argument";
    case ErrorCode::kDeviceGone:
      return "device_gone";
    case ErrorCode::kIoError:
      return "io_error";
    case ErrorCode::kCount:
      break;
  }
  return "unknown";
}

}  // namespace splatmap
