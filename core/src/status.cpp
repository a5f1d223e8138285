#include "core/status.hpp"

namespace core {

const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kNoData:
      return "no_data";
    case Status::kFull:
      return "full";
    case Status::kInvalidArgument:
      return "invalid_argument";
    case Status::kMalformed:
      return "malformed";
    case Status::kBadChecksum:
      return "bad_checksum";
    case Status::kBadVersion:
      return "bad_version";
    case Status::kTooLarge:
      return "too_large";
    case Status::kNotReady:
      return "not_ready";
    case Status::kIoError:
      return "io_error";
    case Status::kTimeout:
      return "timeout";
  }
  return "unknown";
}

}  // namespace core
