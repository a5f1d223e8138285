// C3D writer: Intel (processor type 84), float point data, no analog.
// Layout: block 1 header, blocks 2..1+n parameters, then frames of markers x (X, Y, Z, word 4)
// as little-endian floats, the file padded to whole 512-byte blocks.
// SCALE is negative (float data) with a magnitude derived from the data: large enough that an
// int16 copy could hold every coordinate (max |x| / 32000) and that every residual fits the 8-bit
// residual field (max residual / 255), at least 0.001. Word 4: -1 missing, 0 filled,
// (camera mask << 8 | round(residual / |SCALE|) clamped to 1..255) measured.
#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "host_sim/error.hpp"
#include "host_sim/io/c3d.hpp"

namespace host_sim::io {
namespace {

constexpr std::size_t kBlock = 512;
constexpr std::size_t kLabelsPerParam = 255;           // dims are one byte
constexpr std::size_t kMaxRecordBytes = 32000;         // the next-record offset is an int16
constexpr std::size_t kMaxParamBlocks = 255;           // the section's block count is one byte
constexpr std::uint64_t kMaxFloatFrames = 1ULL << 24;  // LONG_FRAMES is a float

void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFFU));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put_f32(std::vector<std::uint8_t>& out, float f) {
  const auto v = std::bit_cast<std::uint32_t>(f);
  for (int s = 0; s < 32; s += 8) {
    out.push_back(static_cast<std::uint8_t>((v >> s) & 0xFFU));
  }
}
void set_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFFU);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void set_f32(std::uint8_t* p, float f) {
  const auto v = std::bit_cast<std::uint32_t>(f);
  for (int i = 0; i < 4; ++i) {
    p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFU);
  }
}

// Builds the parameter records; the last record's link is set to 0 by finish().
class ParamBuilder {
 public:
  void group(int id, const std::string& name, const std::string& desc) {
    begin(static_cast<std::int8_t>(-id), name);
    put_desc(desc);
    end();
  }
  // Returns where the parameter's data start in the records (for later patching).
  std::size_t param(int group, const std::string& name, std::int8_t type,
                    const std::vector<std::size_t>& dims, const std::vector<std::uint8_t>& data,
                    const std::string& desc = "") {
    begin(static_cast<std::int8_t>(group), name);
    out_.push_back(static_cast<std::uint8_t>(type));
    out_.push_back(static_cast<std::uint8_t>(dims.size()));
    for (std::size_t d : dims) {
      out_.push_back(static_cast<std::uint8_t>(d));
    }
    const std::size_t data_at = out_.size();
    out_.insert(out_.end(), data.begin(), data.end());
    put_desc(desc);
    end();
    return data_at;
  }
  std::size_t int16(int group, const std::string& name, std::uint16_t v,
                    const std::string& desc = "") {
    std::vector<std::uint8_t> d;
    put_u16(d, v);
    return param(group, name, 2, {}, d, desc);
  }
  void int16_pair(int group, const std::string& name, std::uint64_t v) {
    std::vector<std::uint8_t> d;
    put_u16(d, static_cast<std::uint16_t>(v & 0xFFFFU));
    put_u16(d, static_cast<std::uint16_t>((v >> 16) & 0xFFFFU));
    param(group, name, 2, {2}, d);
  }
  void real(int group, const std::string& name, float v, const std::string& desc = "") {
    std::vector<std::uint8_t> d;
    put_f32(d, v);
    param(group, name, 4, {}, d, desc);
  }
  // Char array of `items` (each padded to the longest, at least 1 so dims stay non-zero).
  void text(int group, const std::string& name, const std::vector<std::string>& items,
            bool as_array) {
    std::size_t len = 1;
    for (const std::string& s : items) {
      len = std::max(len, s.size());
    }
    std::vector<std::uint8_t> d;
    for (const std::string& s : items) {
      d.insert(d.end(), s.begin(), s.end());
      d.insert(d.end(), len - s.size(), ' ');
    }
    if (as_array) {
      param(group, name, -1, {len, items.size()}, d);
    } else {
      param(group, name, -1, {len}, d);
    }
  }
  std::vector<std::uint8_t> finish() {
    if (last_link_ != 0) {
      out_[last_link_] = 0;
      out_[last_link_ + 1] = 0;
    }
    return std::move(out_);
  }

 private:
  void begin(std::int8_t id, const std::string& name) {
    out_.push_back(static_cast<std::uint8_t>(name.size()));
    out_.push_back(static_cast<std::uint8_t>(id));
    out_.insert(out_.end(), name.begin(), name.end());
    link_ = out_.size();
    put_u16(out_, 0);
  }
  void put_desc(const std::string& desc) {
    const std::size_t n = std::min<std::size_t>(desc.size(), 255);
    out_.push_back(static_cast<std::uint8_t>(n));
    out_.insert(out_.end(), desc.begin(), desc.begin() + static_cast<std::ptrdiff_t>(n));
  }
  void end() {
    const std::size_t next = out_.size() - link_;
    if (next > kMaxRecordBytes) {
      throw Error("C3D parameter record too large (" + std::to_string(next) + " bytes)");
    }
    set_u16(&out_[link_], static_cast<std::uint16_t>(next));
    last_link_ = link_;
  }

  std::vector<std::uint8_t> out_;
  std::size_t link_ = 0;
  std::size_t last_link_ = 0;
};

// Names cut to what a one-byte dimension can hold.
std::string clip(const std::string& s) {
  return s.substr(0, 255);
}

// LABELS, LABELS2, ... (or DESCRIPTIONS...), each at most 255 entries and one int16-linked record.
void text_series(ParamBuilder& pb, int group, const std::string& base,
                 const std::vector<std::string>& all) {
  std::size_t len = 1;
  for (const std::string& s : all) {
    len = std::max(len, std::min<std::size_t>(s.size(), 255));
  }
  const std::size_t per =
      std::max<std::size_t>(1, std::min(kLabelsPerParam, (kMaxRecordBytes - 64) / len));
  std::size_t k = 1;
  for (std::size_t i = 0; i < all.size() || i == 0; i += per, ++k) {
    std::vector<std::string> part;
    for (std::size_t j = i; j < std::min(all.size(), i + per); ++j) {
      part.push_back(clip(all[j]));
    }
    pb.text(group, k == 1 ? base : base + std::to_string(k), part, true);
    if (all.empty()) {
      break;
    }
  }
}

struct Layout {
  std::vector<std::uint8_t> head;  // header block + parameter blocks
  float scale = -0.1F;
  std::size_t frame_bytes = 0;
  std::size_t data_bytes = 0;  // frames x frame_bytes, padded to a block
};

Layout layout(const Recording& r) {
  const std::size_t markers = r.marker_count();
  const std::uint64_t frames = r.frame_count();
  if (markers > 0xFFFF) {
    throw Error("C3D holds at most 65535 points, recording has " + std::to_string(markers));
  }
  if (frames > kMaxFloatFrames) {
    throw Error("C3D writer supports at most 16777216 frames, recording has " +
                std::to_string(frames));
  }
  if (r.first_frame < 0 || r.first_frame > 0xFFFFFFFFLL) {
    throw Error("C3D cannot store first frame " + std::to_string(r.first_frame));
  }
  if (r.names.size() != markers) {
    throw Error("recording has " + std::to_string(r.names.size()) + " names for " +
                std::to_string(markers) + " markers");
  }
  Layout l;
  // Scale from the data (see the file comment).
  float max_abs = 0.0F;
  float max_res = 0.0F;
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    if (r.states[i] == SampleState::kMissing) {
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const float v = std::fabs(r.xyz_mm[3 * i + static_cast<std::size_t>(k)]);
      if (std::isfinite(v)) {
        max_abs = std::max(max_abs, v);
      }
    }
    if (r.states[i] == SampleState::kMeasured && std::isfinite(r.residual_mm[i])) {
      max_res = std::max(max_res, r.residual_mm[i]);
    }
  }
  float s = std::max({max_abs / 32000.0F, max_res / 255.0F, 0.001F});
  if (max_abs == 0.0F && max_res == 0.0F) {
    s = 0.1F;
  }
  l.scale = -s;

  const double rate = std::isfinite(r.rate_hz) && r.rate_hz > 0.0 ? r.rate_hz : 0.0;
  const auto rate_f = static_cast<float>(rate);
  const std::uint64_t first = static_cast<std::uint64_t>(r.first_frame);
  // No frames: last = first - 1 so the header's range is empty too (impossible from frame 0).
  const std::uint64_t last = frames == 0 ? (first > 0 ? first - 1 : 0) : first + frames - 1;

  // Parameters (data start is patched once the section size is known).
  ParamBuilder pb;
  pb.group(1, "POINT", "3-D point parameters");
  pb.int16(1, "USED", static_cast<std::uint16_t>(markers), "number of points");
  pb.real(1, "SCALE", l.scale, "negative: float data");
  pb.real(1, "RATE", rate_f, "frames per second");
  const std::size_t data_start_at = pb.int16(1, "DATA_START", 0, "first block of point data");
  pb.int16(1, "FRAMES", static_cast<std::uint16_t>(frames >= 0xFFFF ? 0xFFFF : frames),
           "number of frames");
  if (frames >= 0xFFFF) {
    pb.real(1, "LONG_FRAMES", static_cast<float>(frames), "number of frames");
  }
  pb.text(1, "UNITS", {"mm"}, false);
  text_series(pb, 1, "LABELS", r.names);
  if (!r.descriptions.empty()) {
    std::vector<std::string> d = r.descriptions;
    d.resize(markers);
    text_series(pb, 1, "DESCRIPTIONS", d);
  }
  pb.group(2, "ANALOG", "analog data");
  pb.int16(2, "USED", 0, "no analog channels");
  // No analog channels: RATE 0 keeps ANALOG:RATE / POINT:RATE equal to the header's analog
  // samples per frame (0), which strict readers (py-c3d) check.
  pb.real(2, "RATE", 0.0F);
  pb.group(3, "TRIAL", "trial frame range");
  pb.int16_pair(3, "ACTUAL_START_FIELD", first);
  pb.int16_pair(3, "ACTUAL_END_FIELD", last);
  pb.group(4, "MANUFACTURER", "who wrote the file");
  pb.text(4, "COMPANY", {"gapless"}, false);
  pb.text(4, "SOFTWARE", {"host tool 0.1.0"}, false);
  std::vector<std::uint8_t> records = pb.finish();

  const std::size_t param_bytes = 4 + records.size();
  const std::size_t blocks = (param_bytes + kBlock - 1) / kBlock;
  if (blocks > kMaxParamBlocks) {
    throw Error("C3D parameter section would need " + std::to_string(blocks) +
                " blocks (max 255): too many or too long labels");
  }
  const std::size_t data_block = 2 + blocks;

  l.head.assign(kBlock * (1 + blocks), 0);
  std::uint8_t* h = l.head.data();
  h[0] = 2;
  h[1] = 0x50;
  set_u16(h + 2, static_cast<std::uint16_t>(markers));
  set_u16(h + 4, 0);  // analog samples per frame
  set_u16(h + 6, static_cast<std::uint16_t>(std::min<std::uint64_t>(first, 0xFFFF)));
  set_u16(h + 8, static_cast<std::uint16_t>(std::min<std::uint64_t>(last, 0xFFFF)));
  set_u16(h + 10, 0);  // max interpolation gap
  set_f32(h + 12, l.scale);
  set_u16(h + 16, static_cast<std::uint16_t>(data_block));
  set_u16(h + 18, 0);
  set_f32(h + 20, rate_f);
  std::uint8_t* p = h + kBlock;
  p[0] = 1;
  p[1] = 0x50;
  p[2] = static_cast<std::uint8_t>(blocks);
  p[3] = 84;  // Intel
  std::memcpy(p + 4, records.data(), records.size());
  set_u16(p + 4 + data_start_at, static_cast<std::uint16_t>(data_block));
  l.frame_bytes = markers * 16;
  const std::size_t raw = static_cast<std::size_t>(frames) * l.frame_bytes;
  l.data_bytes = (raw + kBlock - 1) / kBlock * kBlock;
  return l;
}

// Encodes frames [f0, f1) into out (appended).
void encode_frames(const Recording& r, float scale, std::size_t f0, std::size_t f1,
                   std::vector<std::uint8_t>& out) {
  const float abs_scale = std::fabs(scale);
  const std::size_t markers = r.marker_count();
  const std::size_t at = out.size();
  out.resize(at + (f1 - f0) * markers * 16);
  std::uint8_t* p = out.data() + at;
  for (std::size_t f = f0; f < f1; ++f) {
    for (std::size_t m = 0; m < markers; ++m, p += 16) {
      const std::size_t i = r.index(f, m);
      const SampleState s = r.states[i];
      if (s == SampleState::kMissing) {
        set_f32(p, 0.0F);
        set_f32(p + 4, 0.0F);
        set_f32(p + 8, 0.0F);
        set_f32(p + 12, -1.0F);
        continue;
      }
      set_f32(p, r.xyz_mm[3 * i]);
      set_f32(p + 4, r.xyz_mm[3 * i + 1]);
      set_f32(p + 8, r.xyz_mm[3 * i + 2]);
      float w = 0.0F;
      if (s == SampleState::kMeasured) {
        const float res = r.residual_mm[i];
        long code = 1;  // measured without a reported residual still has to read as measured
        if (std::isfinite(res) && res > 0.0F) {
          code = std::clamp(std::lround(res / abs_scale), 1L, 255L);
        }
        w = static_cast<float>(((static_cast<long>(r.camera_mask[i]) & 0x7F) << 8) | code);
      }
      set_f32(p + 12, w);
    }
  }
}

}  // namespace

std::vector<std::uint8_t> write_c3d_bytes(const Recording& r) {
  const Layout l = layout(r);
  std::vector<std::uint8_t> out;
  out.reserve(l.head.size() + l.data_bytes);
  out.insert(out.end(), l.head.begin(), l.head.end());
  encode_frames(r, l.scale, 0, r.frame_count(), out);
  out.resize(l.head.size() + l.data_bytes, 0);
  return out;
}

void write_c3d(const Recording& r, const std::string& path) {
  const Layout l = layout(r);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    throw Error(path + ": cannot create (" + std::strerror(errno) + ")");
  }
  const auto put = [&](const std::uint8_t* d, std::size_t n) {
    if (n > 0 && std::fwrite(d, 1, n, f) != n) {
      const std::string why = std::strerror(errno);
      std::fclose(f);
      throw Error(path + ": write failed (" + why + ")");
    }
  };
  put(l.head.data(), l.head.size());
  // Fixed-size buffer: memory stays bounded whatever the recording's length.
  const std::size_t per_chunk =
      l.frame_bytes == 0 ? 1 : std::max<std::size_t>(1, (std::size_t{1} << 20) / l.frame_bytes);
  std::vector<std::uint8_t> buf;
  buf.reserve(std::max<std::size_t>(per_chunk * l.frame_bytes, kBlock));
  std::size_t written = 0;
  for (std::size_t f0 = 0; f0 < r.frame_count() && l.frame_bytes > 0; f0 += per_chunk) {
    buf.clear();
    encode_frames(r, l.scale, f0, std::min(r.frame_count(), f0 + per_chunk), buf);
    put(buf.data(), buf.size());
    written += buf.size();
  }
  buf.assign(l.data_bytes - written, 0);
  put(buf.data(), buf.size());
  if (std::fclose(f) != 0) {
    throw Error(path + ": write failed on close");
  }
}

}  // namespace host_sim::io
