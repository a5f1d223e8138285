// Test helper: builds small C3D files byte by byte in any of the three processor formats, so
// that each reader rule can be tested on a file whose every byte the test controls.
// Callers: the C3D tests only. Cost: O(file size).
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <string>
#include <vector>

namespace c3d_test {

enum class Proc : std::uint8_t { kIntel = 84, kDec = 85, kMips = 86 };

// Number encoding for one processor type.
struct Enc {
  Proc proc = Proc::kIntel;

  void u16(std::vector<std::uint8_t>& out, std::uint16_t v) const {
    const auto lo = static_cast<std::uint8_t>(v & 0xFFU);
    const auto hi = static_cast<std::uint8_t>(v >> 8);
    if (proc == Proc::kMips) {
      out.push_back(hi);
      out.push_back(lo);
    } else {
      out.push_back(lo);
      out.push_back(hi);
    }
  }
  void i16(std::vector<std::uint8_t>& out, std::int16_t v) const {
    u16(out, static_cast<std::uint16_t>(v));
  }
  void f32(std::vector<std::uint8_t>& out, float v) const {
    std::uint32_t bits = std::bit_cast<std::uint32_t>(v);
    if (proc == Proc::kDec) {
      // VAX F-float = IEEE pattern of 4v with its 16-bit halves swapped (normal numbers only).
      bits = v == 0.0F ? 0U : std::bit_cast<std::uint32_t>(v * 4.0F);
      const auto hi = static_cast<std::uint16_t>(bits >> 16);
      const auto lo = static_cast<std::uint16_t>(bits & 0xFFFFU);
      u16(out, hi);
      u16(out, lo);
      return;
    }
    if (proc == Proc::kMips) {
      for (int s = 24; s >= 0; s -= 8) {
        out.push_back(static_cast<std::uint8_t>((bits >> s) & 0xFFU));
      }
    } else {
      for (int s = 0; s < 32; s += 8) {
        out.push_back(static_cast<std::uint8_t>((bits >> s) & 0xFFU));
      }
    }
  }
};

struct Param {
  std::string group;
  std::string name;
  int type = 2;  // -1 char, 1 byte, 2 int16, 4 float
  std::vector<std::uint8_t> dims;
  std::vector<std::uint8_t> raw;   // encoded data
  std::int16_t link_override = 0;  // non-zero: write this as the next-record offset
  bool use_override = false;
};

struct Spec {
  Proc proc = Proc::kIntel;
  std::uint8_t param_block = 2;
  std::uint16_t points = 0;
  std::uint16_t analog_words = 0;  // header word 3
  std::uint16_t first = 1;
  std::uint16_t last = 0;
  float scale = -0.1F;
  std::uint16_t data_start = 0;  // header word 9; 0 = right after the parameters
  std::uint16_t analog_spf = 0;
  float rate = 100.0F;
  std::vector<Param> params;
  bool no_parameter_section = false;  // block count 0
  std::vector<std::uint8_t> data;     // encoded frames
};

class Builder {
 public:
  explicit Builder(Proc p) : spec_{}, enc_{p} { spec_.proc = p; }
  Spec& spec() { return spec_; }
  const Enc& enc() const { return enc_; }

  void int16(const std::string& g, const std::string& n, const std::vector<std::int16_t>& v,
             bool as_array = false) {
    Param p{g, n, 2, {}, {}, 0, false};
    if (as_array || v.size() != 1) {
      p.dims.push_back(static_cast<std::uint8_t>(v.size()));
    }
    for (std::int16_t x : v) {
      enc_.i16(p.raw, x);
    }
    spec_.params.push_back(p);
  }
  void real(const std::string& g, const std::string& n, const std::vector<float>& v) {
    Param p{g, n, 4, {}, {}, 0, false};
    if (v.size() != 1) {
      p.dims.push_back(static_cast<std::uint8_t>(v.size()));
    }
    for (float x : v) {
      enc_.f32(p.raw, x);
    }
    spec_.params.push_back(p);
  }
  void text(const std::string& g, const std::string& n, const std::vector<std::string>& v) {
    Param p{g, n, -1, {}, {}, 0, false};
    std::size_t len = 1;
    for (const auto& s : v) {
      len = std::max(len, s.size());
    }
    p.dims.push_back(static_cast<std::uint8_t>(len));
    p.dims.push_back(static_cast<std::uint8_t>(v.size()));
    for (const auto& s : v) {
      p.raw.insert(p.raw.end(), s.begin(), s.end());
      p.raw.insert(p.raw.end(), len - s.size(), ' ');
    }
    spec_.params.push_back(p);
  }

  // Appends one point sample to the data (int16 when the spec's scale > 0, else float).
  void point(float x, float y, float z, float word4) {
    if (spec_.scale > 0.0F) {
      enc_.i16(spec_.data, static_cast<std::int16_t>(x));
      enc_.i16(spec_.data, static_cast<std::int16_t>(y));
      enc_.i16(spec_.data, static_cast<std::int16_t>(z));
      enc_.i16(spec_.data, static_cast<std::int16_t>(word4));
    } else {
      enc_.f32(spec_.data, x);
      enc_.f32(spec_.data, y);
      enc_.f32(spec_.data, z);
      enc_.f32(spec_.data, word4);
    }
  }
  void analog(float v) {
    if (spec_.scale > 0.0F) {
      enc_.i16(spec_.data, static_cast<std::int16_t>(v));
    } else {
      enc_.f32(spec_.data, v);
    }
  }

  std::vector<std::uint8_t> build() const {
    // Records, groups first with ids in order of appearance.
    std::vector<std::string> groups;
    for (const Param& p : spec_.params) {
      if (std::find(groups.begin(), groups.end(), p.group) == groups.end()) {
        groups.push_back(p.group);
      }
    }
    std::vector<std::uint8_t> rec;
    std::vector<std::size_t> links;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      rec.push_back(static_cast<std::uint8_t>(groups[g].size()));
      rec.push_back(static_cast<std::uint8_t>(-static_cast<int>(g + 1)));
      rec.insert(rec.end(), groups[g].begin(), groups[g].end());
      links.push_back(rec.size());
      enc_.u16(rec, 3);  // link(2) + desc_len(1)
      rec.push_back(0);
    }
    for (const Param& p : spec_.params) {
      const auto gid =
          static_cast<int>(std::find(groups.begin(), groups.end(), p.group) - groups.begin() + 1);
      rec.push_back(static_cast<std::uint8_t>(p.name.size()));
      rec.push_back(static_cast<std::uint8_t>(gid));
      rec.insert(rec.end(), p.name.begin(), p.name.end());
      const std::size_t link_at = rec.size();
      links.push_back(link_at);
      enc_.u16(rec, 0);
      rec.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(p.type)));
      rec.push_back(static_cast<std::uint8_t>(p.dims.size()));
      rec.insert(rec.end(), p.dims.begin(), p.dims.end());
      rec.insert(rec.end(), p.raw.begin(), p.raw.end());
      rec.push_back(0);  // description length
      const auto next = static_cast<std::int16_t>(
          p.use_override ? p.link_override : static_cast<std::int16_t>(rec.size() - link_at));
      std::vector<std::uint8_t> tmp;
      enc_.i16(tmp, next);
      rec[link_at] = tmp[0];
      rec[link_at + 1] = tmp[1];
    }
    if (!links.empty() && !spec_.params.empty() && !spec_.params.back().use_override) {
      rec[links.back()] = 0;
      rec[links.back() + 1] = 0;
    }
    const std::size_t blocks = spec_.no_parameter_section ? 0 : (4 + rec.size() + 511) / 512;
    const std::size_t pstart = (spec_.param_block - 1) * std::size_t{512};
    const std::size_t data_block = spec_.data_start != 0
                                       ? spec_.data_start
                                       : spec_.param_block + std::max<std::size_t>(blocks, 1);
    std::vector<std::uint8_t> out(std::max((data_block - 1) * 512, pstart + 4 + rec.size()), 0);
    std::vector<std::uint8_t> h;
    h.push_back(spec_.param_block);
    h.push_back(0x50);
    enc_.u16(h, spec_.points);
    enc_.u16(h, spec_.analog_words);
    enc_.u16(h, spec_.first);
    enc_.u16(h, spec_.last);
    enc_.u16(h, 0);
    enc_.f32(h, spec_.scale);
    enc_.u16(h, static_cast<std::uint16_t>(data_block));
    enc_.u16(h, spec_.analog_spf);
    enc_.f32(h, spec_.rate);
    std::copy(h.begin(), h.end(), out.begin());
    out[pstart] = 1;
    out[pstart + 1] = 0x50;
    out[pstart + 2] = static_cast<std::uint8_t>(blocks);
    out[pstart + 3] = static_cast<std::uint8_t>(spec_.proc);
    if (!spec_.no_parameter_section) {
      std::copy(rec.begin(), rec.end(), out.begin() + static_cast<std::ptrdiff_t>(pstart + 4));
    }
    out.insert(out.end(), spec_.data.begin(), spec_.data.end());
    return out;
  }

 private:
  Spec spec_;
  Enc enc_;
};

}  // namespace c3d_test
