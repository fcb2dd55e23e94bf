#include "drivers/frame_source.hpp"

namespace splatmap {

void SourceStats::count(const ReadResult& r) {
  if (r.status == ReadStatus::kFrame) ++frames_delivered;
  if (r.status == ReadStatus::kSkipped) {
    ++frames_skipped;
    if (r.error) ++skipped_by_code[static_cast<size_t>(r.error->code)];
  }
}

}  // namespace splatmap
