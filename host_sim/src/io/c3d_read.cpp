// C3D reader. Order of trust: the parameter section over the header (the header is a copy that
// real writers often leave stale), and the bytes actually present over both (a frame count the
// data cannot hold is cut to what is there, with a warning). Every offset read from the file is
// checked against the bytes present before use; allocations are sized from counts that have
// already been checked against the file size.
#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "host_sim/error.hpp"
#include "host_sim/io/c3d.hpp"

namespace host_sim::io {
namespace {

constexpr std::size_t kBlock = 512;
constexpr std::size_t kChunkBytes = std::size_t{1} << 20;  // streaming read buffer

enum class Processor : std::uint8_t { kIntel, kDec, kMips };

const char* processor_name(Processor p) {
  switch (p) {
    case Processor::kIntel:
      return "intel";
    case Processor::kDec:
      return "dec";
    case Processor::kMips:
      return "mips";
  }
  return "intel";
}

// Number decoding for one processor type (byte order + float format).
struct Codec {
  Processor proc = Processor::kIntel;

  [[nodiscard]] std::uint16_t u16(const std::uint8_t* p) const noexcept {
    if (proc == Processor::kMips) {
      return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
    }
    return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
  }
  [[nodiscard]] std::int16_t i16(const std::uint8_t* p) const noexcept {
    return static_cast<std::int16_t>(u16(p));
  }
  [[nodiscard]] float f32(const std::uint8_t* p) const noexcept {
    const auto b = [p](int i) { return static_cast<std::uint32_t>(p[i]); };
    switch (proc) {
      case Processor::kIntel:
        return std::bit_cast<float>(b(0) | (b(1) << 8) | (b(2) << 16) | (b(3) << 24));
      case Processor::kMips:
        return std::bit_cast<float>((b(0) << 24) | (b(1) << 16) | (b(2) << 8) | b(3));
      case Processor::kDec:
        return vax_f(b(2) | (b(3) << 8) | (b(0) << 16) | (b(1) << 24));
    }
    return 0.0F;
  }

  // VAX F-float with its 16-bit halves already swapped into IEEE order: same field layout, but
  // value = 0.1m x 2^(e-128), i.e. the IEEE reading / 4. Computed exactly (not by dividing an
  // IEEE reinterpretation) so exponents 0 and 255 mean what they mean on a VAX.
  [[nodiscard]] static float vax_f(std::uint32_t bits) noexcept {
    const std::uint32_t e = (bits >> 23) & 0xFFU;
    const bool negative = (bits >> 31) != 0U;
    if (e == 0) {
      // Zero, or the "reserved operand" (sign set) that would trap on a VAX.
      return negative ? std::numeric_limits<float>::quiet_NaN() : 0.0F;
    }
    const auto mantissa = static_cast<float>((bits & 0x7FFFFFU) | 0x800000U);
    const float v = std::ldexp(mantissa, static_cast<int>(e) - 129 - 23);
    return negative ? -v : v;
  }
};

std::string upper(std::string s) {
  for (char& c : s) {
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  return s;
}

std::string trim(const std::string& s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  const auto blank = [](char c) {
    return c == '\0' || std::isspace(static_cast<unsigned char>(c)) != 0;
  };
  while (b < e && blank(s[b])) {
    ++b;
  }
  while (e > b && blank(s[e - 1])) {
    --e;
  }
  return s.substr(b, e - b);
}

// Where the bytes come from: memory (no copy) or a file read on demand.
class Source {
 public:
  virtual ~Source() = default;
  [[nodiscard]] virtual std::size_t size() const = 0;
  // Pointer to bytes [off, off+len) (caller has checked the range), valid until the next call.
  [[nodiscard]] virtual const std::uint8_t* view(std::size_t off, std::size_t len) = 0;
};

class MemorySource final : public Source {
 public:
  MemorySource(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  [[nodiscard]] std::size_t size() const override { return size_; }
  [[nodiscard]] const std::uint8_t* view(std::size_t off, std::size_t /*len*/) override {
    return data_ + off;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
};

class FileSource final : public Source {
 public:
  explicit FileSource(const std::string& path) : path_(path) {
    file_ = std::fopen(path.c_str(), "rb");
    if (file_ == nullptr) {
      throw Error(path + ": cannot open (" + std::strerror(errno) + ")");
    }
    if (std::fseek(file_, 0, SEEK_END) != 0) {
      std::fclose(file_);
      throw Error(path + ": cannot seek");
    }
    const long end = std::ftell(file_);
    if (end < 0) {
      std::fclose(file_);
      throw Error(path + ": cannot tell its size (not a regular file?)");
    }
    size_ = static_cast<std::size_t>(end);
  }
  ~FileSource() override { std::fclose(file_); }
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;

  [[nodiscard]] std::size_t size() const override { return size_; }
  [[nodiscard]] const std::uint8_t* view(std::size_t off, std::size_t len) override {
    buf_.resize(len);
    if (len == 0) {
      return buf_.data();
    }
    if (std::fseek(file_, static_cast<long>(off), SEEK_SET) != 0 ||
        std::fread(buf_.data(), 1, len, file_) != len) {
      throw Error(path_ + ": read error at byte " + std::to_string(off));
    }
    return buf_.data();
  }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::size_t size_ = 0;
  std::vector<std::uint8_t> buf_;
};

// One parameter record; data points into the parameter buffer.
struct Param {
  int group_id = 0;
  std::string name;  // upper case
  int type = 0;      // -1 char, 1 byte, 2 int16, 4 float
  std::vector<std::size_t> dims;
  const std::uint8_t* data = nullptr;
  std::size_t elements = 0;
};

class Parameters {
 public:
  std::vector<Param> params;
  std::vector<std::pair<int, std::string>> groups;  // id (positive), name upper case

  [[nodiscard]] const Param* find(const std::string& group, const std::string& name) const {
    for (const auto& [id, gname] : groups) {
      if (gname != group) {
        continue;
      }
      for (const Param& p : params) {
        if (p.group_id == id && p.name == name) {
          return &p;
        }
      }
    }
    return nullptr;
  }
  [[nodiscard]] bool has_group(const std::string& group) const {
    return std::any_of(groups.begin(), groups.end(),
                       [&](const auto& g) { return g.second == group; });
  }
};

// Numeric value of element i (int16 read as signed), nullopt for char data or out of range.
std::optional<double> number(const Codec& c, const Param* p, std::size_t i = 0) {
  if (p == nullptr || i >= p->elements) {
    return std::nullopt;
  }
  switch (p->type) {
    case 1:
      return static_cast<double>(p->data[i]);
    case 2:
      return static_cast<double>(c.i16(p->data + 2 * i));
    case 4:
      return static_cast<double>(c.f32(p->data + 4 * i));
    default:
      return std::nullopt;
  }
}

// A count: int16 stored counts above 32767 wrap negative, so int16 is read unsigned here.
std::optional<std::uint32_t> count(const Codec& c, const Param* p, std::size_t i = 0) {
  if (p == nullptr || i >= p->elements) {
    return std::nullopt;
  }
  if (p->type == 2) {
    return c.u16(p->data + 2 * i);
  }
  const std::optional<double> v = number(c, p, i);
  if (!v || !std::isfinite(*v) || *v < 0.0 || *v > 4.0e9) {
    return std::nullopt;
  }
  return static_cast<std::uint32_t>(std::lround(*v));
}

// Strings of a char parameter: first dim is the length, the rest enumerate entries.
std::vector<std::string> strings(const Param* p) {
  std::vector<std::string> out;
  if (p == nullptr || p->type != -1) {
    return out;
  }
  if (p->dims.empty()) {
    out.emplace_back(reinterpret_cast<const char*>(p->data), p->elements);
    out.back() = trim(out.back());
    return out;
  }
  const std::size_t len = p->dims[0];
  if (len == 0) {
    return out;
  }
  const std::size_t n = p->elements / len;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(trim(std::string(reinterpret_cast<const char*>(p->data + i * len), len)));
  }
  return out;
}

// Two 16-bit words, low first (TRIAL:ACTUAL_*_FIELD, and an int16 POINT:LONG_FRAMES).
std::optional<std::uint64_t> long_field(const Codec& c, const Param* p) {
  if (p == nullptr) {
    return std::nullopt;
  }
  if (p->type == 2 && p->elements >= 2) {
    return std::uint64_t{c.u16(p->data)} + (std::uint64_t{c.u16(p->data + 2)} << 16);
  }
  const std::optional<double> v = number(c, p);
  if (!v || !std::isfinite(*v) || *v < 0.0 || *v > 1.0e12) {
    return std::nullopt;
  }
  return static_cast<std::uint64_t>(std::llround(*v));
}

class Reader {
 public:
  Reader(Source& src, std::string name, const C3dReadOptions& opt)
      : src_(src), name_(std::move(name)), opt_(opt) {}

  Recording read();

 private:
  [[noreturn]] void fail(const std::string& why) const { throw Error(name_ + ": " + why); }
  void warn(const std::string& w) { rec_.warnings.push_back(w); }

  void read_header();
  void read_parameters();
  void parse_records(const std::uint8_t* buf, std::size_t section_len, std::size_t window_len);
  void decode_points();
  std::vector<std::size_t> choose_points(std::size_t points);

  Source& src_;
  std::string name_;
  C3dReadOptions opt_;
  Recording rec_;
  Codec codec_;
  std::array<std::uint8_t, kBlock> header_{};
  std::vector<std::uint8_t> param_buf_;
  Parameters params_;
  bool have_params_ = false;
  std::size_t param_block_ = 0;
  std::size_t param_blocks_ = 0;
};

void Reader::read_header() {
  const std::size_t size = src_.size();
  if (size == 0) {
    fail("empty file");
  }
  if (size < kBlock) {
    fail("too short for a C3D header (" + std::to_string(size) + " bytes, need 512)");
  }
  std::memcpy(header_.data(), src_.view(0, kBlock), kBlock);
  if (header_[1] != 0x50) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", header_[1]);
    fail(std::string("not a C3D file (byte 2 is ") + hex + ", a C3D header has 0x50)");
  }
  param_block_ = header_[0];
}

void Reader::read_parameters() {
  const std::size_t size = src_.size();
  // Processor type first: it decides how to read everything else, the header included.
  bool proc_known = false;
  if (param_block_ >= 2 && (param_block_ - 1) * kBlock + 4 <= size) {
    const std::size_t start = (param_block_ - 1) * kBlock;
    const std::uint8_t* ph = src_.view(start, 4);
    param_blocks_ = ph[2];
    const int ptype = ph[3];
    if (ptype >= 84 && ptype <= 86) {
      codec_.proc =
          ptype == 84 ? Processor::kIntel : (ptype == 85 ? Processor::kDec : Processor::kMips);
      proc_known = true;
    } else {
      warn("parameter section processor type " + std::to_string(ptype) +
           " is not 84/85/86; assuming Intel");
    }
    if (param_blocks_ == 0) {
      warn("no parameter section (its block count is 0); using the header only");
    } else {
      // Records must start inside the declared section, but a record's data may run past its
      // end (parameterOverflow.c3d) as far as the data section (or the file end).
      const std::size_t section_len = std::min(param_blocks_ * kBlock, size - start);
      std::size_t window_end = start + section_len;
      const std::size_t header_data_block = Codec{codec_.proc}.u16(&header_[16]);
      if (header_data_block >= 2 && (header_data_block - 1) * kBlock > window_end) {
        window_end = std::min(size, (header_data_block - 1) * kBlock);
      }
      if (section_len < param_blocks_ * kBlock) {
        warn("parameter section declares " + std::to_string(param_blocks_) +
             " blocks but the file ends after " + std::to_string(section_len) + " bytes of it");
      }
      const std::uint8_t* p = src_.view(start, window_end - start);
      param_buf_.assign(p, p + (window_end - start));
      parse_records(param_buf_.data(), section_len, param_buf_.size());
      have_params_ = !params_.params.empty();
      if (!have_params_) {
        warn("parameter section holds no readable parameters; using the header only");
      }
    }
  } else {
    warn("header names parameter block " + std::to_string(param_block_) +
         ", outside the file; using the header only");
  }
  (void)proc_known;
  rec_.processor = processor_name(codec_.proc);
}

void Reader::parse_records(const std::uint8_t* buf, std::size_t section_len,
                           std::size_t window_len) {
  // Each step moves strictly forward (bad links fall back to the record's own end), so the walk
  // ends within section_len steps.
  std::size_t pos = 4;
  while (pos + 2 <= section_len) {
    const auto name_len_signed = static_cast<std::int8_t>(buf[pos]);
    const auto id = static_cast<std::int8_t>(buf[pos + 1]);
    if (name_len_signed == 0 || id == 0) {
      break;  // end of the chain (or garbage that looks like it)
    }
    const std::size_t name_len =
        static_cast<std::size_t>(std::abs(static_cast<int>(name_len_signed)));
    const std::size_t off_pos = pos + 2 + name_len;
    if (off_pos + 2 > window_len) {
      warn("parameter record at byte " + std::to_string(pos) + " runs past the section");
      break;
    }
    const std::string rname =
        upper(std::string(reinterpret_cast<const char*>(buf + pos + 2), name_len));
    const std::int16_t offset = codec_.i16(buf + off_pos);
    const std::size_t body = off_pos + 2;
    std::size_t natural_end = 0;  // where the record ends by its own contents
    if (id < 0) {
      const std::size_t desc_len = body < window_len ? buf[body] : 0;
      natural_end = body + 1 + desc_len;
      params_.groups.emplace_back(-static_cast<int>(id), rname);
    } else {
      if (body + 2 > window_len) {
        warn("parameter " + rname + " runs past the parameter section; ignored");
        break;
      }
      Param p;
      p.group_id = id;
      p.name = rname;
      p.type = static_cast<std::int8_t>(buf[body]);
      const std::size_t ndims = buf[body + 1];
      const std::size_t data_pos = body + 2 + ndims;
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
        warn("parameter " + rname + " has unknown type " + std::to_string(p.type) + "; ignored");
        p.type = 0;
      }
      if (data_pos > window_len) {
        warn("parameter " + rname + " runs past the parameter section; ignored");
        break;
      }
      std::size_t n = 1;
      for (std::size_t d = 0; d < ndims; ++d) {
        p.dims.push_back(buf[body + 2 + d]);
        n *= buf[body + 2 + d];  // at most 255^255 in theory: capped below
        if (n > window_len) {
          break;
        }
      }
      const std::size_t bytes = n * static_cast<std::size_t>(std::abs(p.type));
      const bool overflows = p.type != 0 && (n > window_len || data_pos + bytes > window_len);
      if (overflows) {
        // Its size cannot be right; its link may still be (natural_end stays 0 = unknown).
        warn("parameter " + rname + " data run past the end of the parameter section; ignored");
      } else if (p.type != 0) {
        if (data_pos + bytes > section_len) {
          warn("parameter " + rname + " data extend past the parameter section");
        }
        p.data = buf + data_pos;
        p.elements = n;
        params_.params.push_back(std::move(p));
      }
      if (!overflows) {
        const std::size_t desc_at = data_pos + bytes;
        natural_end = desc_at + 1 + (desc_at < window_len ? buf[desc_at] : 0);
      }
    }
    if (offset == 0) {
      break;
    }
    const long long next = static_cast<long long>(off_pos) + offset;
    if (next <= static_cast<long long>(pos) || next + 2 > static_cast<long long>(section_len)) {
      // A corrupt link (sgi_int.c3d's 16129, sample18's -1): continue right after the record.
      warn("parameter " + rname + " links to byte " + std::to_string(next) +
           ", outside the parameter section; continuing after its own contents");
      if (natural_end <= pos) {
        break;
      }
      pos = natural_end;
      continue;
    }
    pos = static_cast<std::size_t>(next);
  }
  // Parameters point to groups by id; groups may come after their parameters.
  std::vector<int> orphans;
  for (const Param& p : params_.params) {
    const bool known = std::any_of(params_.groups.begin(), params_.groups.end(),
                                   [&](const auto& g) { return g.first == p.group_id; });
    if (!known && std::find(orphans.begin(), orphans.end(), p.group_id) == orphans.end()) {
      orphans.push_back(p.group_id);
      warn("parameters of undefined group " + std::to_string(p.group_id) + " ignored");
    }
  }
}

// Reserves the recording's arrays before resize() fills them, asking the kernel for transparent
// huge pages on the large ones: first-touch page faults are most of the cost of reading a long
// recording (216 MB for 10 min x 100 markers), and 2 MiB pages make them 512 times fewer.
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::size_t kPage = 4096;
  const std::size_t bytes = n * sizeof(T);
  if (bytes >= (std::size_t{8} << 20)) {
    const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
    const std::uintptr_t lo = (begin + kPage - 1) / kPage * kPage;
    const std::uintptr_t hi = (begin + bytes) / kPage * kPage;
    if (hi > lo) {
      (void)madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);  // a hint only
    }
  }
#endif
}

void reserve_large(Recording& r, std::size_t samples) {
  reserve_huge(r.xyz_mm, 3 * samples);
  reserve_huge(r.states, samples);
  reserve_huge(r.residual_mm, samples);
  reserve_huge(r.camera_mask, samples);
}

std::string format_count(std::uint64_t n) {
  return std::to_string(n);
}

std::vector<std::size_t> Reader::choose_points(std::size_t points) {
  std::vector<std::string> labels;
  std::vector<std::string> descs;
  bool have_desc = false;
  for (int k = 1; labels.size() < points; ++k) {
    const std::string suffix = k == 1 ? "" : std::to_string(k);
    const Param* p = params_.find("POINT", "LABELS" + suffix);
    if (p == nullptr) {
      break;
    }
    for (std::string& s : strings(p)) {
      labels.push_back(std::move(s));
    }
  }
  for (int k = 1; descs.size() < points; ++k) {
    const std::string suffix = k == 1 ? "" : std::to_string(k);
    const Param* p = params_.find("POINT", "DESCRIPTIONS" + suffix);
    if (p == nullptr) {
      break;
    }
    have_desc = true;
    for (std::string& s : strings(p)) {
      descs.push_back(std::move(s));
    }
  }
  if (have_params_ && points > 0 && labels.size() < points) {
    warn("POINT:LABELS name " + std::to_string(labels.size()) + " of " + std::to_string(points) +
         " points; the rest are called Point<N>");
  }
  labels.resize(points);
  descs.resize(points);

  // Vicon stores model outputs (joint angles, forces, ...) as POINTs and lists their labels in
  // these parameters: they are not markers.
  std::unordered_set<std::string> model_outputs;
  if (opt_.skip_model_outputs) {
    for (const char* key : {"ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS"}) {
      for (std::string& s : strings(params_.find("POINT", key))) {
        if (!s.empty()) {
          model_outputs.insert(std::move(s));
        }
      }
    }
  }
  std::vector<std::size_t> keep;
  keep.reserve(points);
  std::unordered_set<std::string> used;
  std::size_t renamed = 0;
  for (std::size_t i = 0; i < points; ++i) {
    if (!labels[i].empty() && model_outputs.count(labels[i]) != 0) {
      continue;
    }
    std::string n = labels[i].empty() ? "Point" + std::to_string(i + 1) : labels[i];
    if (!used.insert(n).second) {
      for (int k = 2;; ++k) {
        std::string alt = n + "#" + std::to_string(k);
        if (used.insert(alt).second) {
          n = std::move(alt);
          break;
        }
      }
      ++renamed;
    }
    keep.push_back(i);
    rec_.names.push_back(std::move(n));
    if (have_desc) {
      rec_.descriptions.push_back(std::move(descs[i]));
    }
  }
  if (renamed > 0) {
    warn(std::to_string(renamed) + " duplicate point labels made unique with a #N suffix");
  }
  if (keep.size() < points) {
    warn(std::to_string(points - keep.size()) +
         " model-output points (POINT:ANGLES/FORCES/MOMENTS/POWERS/SCALARS/REACTIONS) skipped");
  }
  return keep;
}

Recording Reader::read() {
  read_header();
  read_parameters();
  rec_.format = "c3d";
  const Codec& c = codec_;
  const std::uint16_t h_points = c.u16(&header_[2]);
  const std::uint16_t h_analog = c.u16(&header_[4]);
  const std::uint16_t h_first = c.u16(&header_[6]);
  const std::uint16_t h_last = c.u16(&header_[8]);
  const float h_scale = c.f32(&header_[12]);
  const std::uint16_t h_data_start = c.u16(&header_[16]);
  const std::uint16_t h_analog_spf = c.u16(&header_[18]);
  const float h_rate = c.f32(&header_[20]);

  // Points.
  std::size_t points = h_points;
  if (const auto used = count(c, params_.find("POINT", "USED"))) {
    if (*used != h_points) {
      warn("header says " + std::to_string(h_points) + " points, POINT:USED " +
           std::to_string(*used) + "; using POINT:USED");
    }
    points = *used;
  } else if (have_params_) {
    warn("POINT:USED absent; using the header's " + std::to_string(h_points) + " points");
  }

  // Scale (sign = encoding).
  double scale = static_cast<double>(h_scale);
  if (const auto s = number(c, params_.find("POINT", "SCALE"))) {
    scale = *s;
  }
  if (!std::isfinite(scale) || scale == 0.0) {
    const bool header_ok = std::isfinite(h_scale) && h_scale != 0.0F;
    warn("POINT:SCALE is " + std::to_string(scale) +
         (header_ok ? "; using the header's scale" : "; assuming int16 with scale 1"));
    scale = header_ok ? static_cast<double>(h_scale) : 1.0;
  }
  const bool is_float = scale < 0.0;
  const double abs_scale = std::fabs(scale);
  rec_.point_encoding = is_float ? "float" : "int16";
  const std::size_t word_bytes = is_float ? 4 : 2;

  // Rate.
  double rate = static_cast<double>(h_rate);
  if (const auto r = number(c, params_.find("POINT", "RATE"))) {
    rate = *r;
  }
  if (!std::isfinite(rate) || rate <= 0.0) {
    if (std::isfinite(h_rate) && h_rate > 0.0F) {
      warn("POINT:RATE is not a positive number; using the header's rate");
      rate = static_cast<double>(h_rate);
    } else {
      warn("no valid point rate in the file; rate unknown (0)");
      rate = 0.0;
    }
  }
  rec_.rate_hz = rate;

  // Units.
  double unit_mm = 1.0;
  {
    std::string unit;
    for (const std::string& u : strings(params_.find("POINT", "UNITS"))) {
      if (!u.empty()) {
        unit = u;
        break;
      }
    }
    if (unit.empty()) {
      unit = "mm";
      if (have_params_ && points > 0) {
        warn("POINT:UNITS absent or empty; assuming mm");
      }
    }
    rec_.units_original = unit;
    unit_mm = mm_per_unit(unit);
    if (unit_mm <= 0.0) {
      warn("POINT:UNITS \"" + unit + "\" not understood; values kept as if mm");
      unit_mm = 1.0;
    }
  }

  // Vendor.
  {
    std::string vendor;
    for (const char* key : {"COMPANY", "SOFTWARE"}) {
      const std::vector<std::string> v = strings(params_.find("MANUFACTURER", key));
      if (!v.empty() && !v[0].empty()) {
        vendor += (vendor.empty() ? "" : " ") + v[0];
      }
    }
    rec_.vendor = vendor;
  }

  // First frame.
  std::uint64_t first = h_first;
  const std::optional<std::uint64_t> trial_start =
      long_field(c, params_.find("TRIAL", "ACTUAL_START_FIELD"));
  const std::optional<std::uint64_t> trial_end =
      long_field(c, params_.find("TRIAL", "ACTUAL_END_FIELD"));
  if (trial_start && *trial_start != h_first && (h_first == 0xFFFF || *trial_start > 0xFFFF)) {
    first = *trial_start;  // the long form, for frame numbers beyond 16 bits
  }
  rec_.first_frame = static_cast<std::int64_t>(first);

  // Analog words that follow each frame's points.
  std::size_t analog_words = h_analog;
  std::optional<std::size_t> param_analog;
  if (const auto used = count(c, params_.find("ANALOG", "USED"))) {
    std::size_t spf = h_analog_spf;
    const std::optional<double> arate = number(c, params_.find("ANALOG", "RATE"));
    if (arate && std::isfinite(*arate) && *arate > 0.0 && rate > 0.0) {
      spf = static_cast<std::size_t>(std::lround(std::min(*arate / rate, 65535.0)));
    }
    param_analog = static_cast<std::size_t>(*used) * (*used == 0 ? 0 : spf);
  }

  // Data start.
  std::size_t data_block = h_data_start;
  if (const auto ds = count(c, params_.find("POINT", "DATA_START"))) {
    if (*ds >= 2) {
      data_block = *ds;
      if (*ds != h_data_start) {
        warn("header data start block " + std::to_string(h_data_start) +
             " differs from POINT:DATA_START " + std::to_string(*ds) + "; using the parameter");
      }
    } else {
      warn("POINT:DATA_START is " + std::to_string(*ds) + "; using header block " +
           std::to_string(h_data_start));
    }
  }
  if (data_block < 2) {
    const std::size_t after = (param_block_ >= 2 ? param_block_ : 2) + param_blocks_;
    warn("no valid data start block; assuming block " + std::to_string(after) +
         " after the parameters");
    data_block = after;
  }
  const std::size_t size = src_.size();
  const std::size_t data_off = (data_block - 1) * kBlock;
  const std::size_t avail = data_off < size ? size - data_off : 0;

  // Frames declared.
  std::optional<std::uint64_t> declared;
  const std::uint64_t header_frames = h_last >= h_first ? std::uint64_t{h_last} - h_first + 1 : 0;
  if (const Param* pf = params_.find("POINT", "FRAMES")) {
    std::optional<std::uint64_t> v;
    if (const auto n = count(c, pf)) {
      v = *n;
    }
    if (v && *v == 0xFFFF) {
      if (const auto lf = long_field(c, params_.find("POINT", "LONG_FRAMES"))) {
        v = *lf;
      } else if (trial_start && trial_end && *trial_end >= *trial_start) {
        v = *trial_end - *trial_start + 1;
      } else {
        v.reset();  // 65535 without the long form: count what the file holds
        warn("POINT:FRAMES is 65535 and no LONG_FRAMES / TRIAL fields; counting the data");
      }
    }
    if (!v && !(count(c, pf) && *count(c, pf) == 0xFFFF)) {
      warn("POINT:FRAMES is not a usable number; counting the data");
    }
    declared = v;
  }
  if (!declared && !have_params_) {
    declared = header_frames;
  } else if (!declared && have_params_ && params_.find("POINT", "FRAMES") == nullptr) {
    declared = header_frames;
    warn("POINT:FRAMES absent; using the header's " + format_count(header_frames) + " frames");
  }
  if (declared && *declared != header_frames && h_last != 0xFFFF && have_params_ &&
      params_.find("POINT", "FRAMES") != nullptr) {
    warn("header says " + format_count(header_frames) + " frames (" + std::to_string(h_first) +
         ".." + std::to_string(h_last) + "), POINT:FRAMES " + format_count(*declared) +
         "; using POINT:FRAMES");
  }

  // Choose the analog layout: the parameters, unless only the header's makes the frames fit.
  if (param_analog && *param_analog != analog_words) {
    const std::size_t per_param = (points * 4 + *param_analog) * word_bytes;
    const std::size_t per_header = (points * 4 + analog_words) * word_bytes;
    const std::uint64_t want = declared.value_or(0);
    const bool param_fits = per_param == 0 || want <= avail / per_param;
    const bool header_fits = per_header == 0 || want <= avail / per_header;
    if (param_fits || !header_fits) {
      warn("header says " + std::to_string(analog_words) +
           " analog samples per frame, ANALOG group " + std::to_string(*param_analog) +
           "; using the ANALOG group");
      analog_words = *param_analog;
    } else {
      warn("ANALOG group implies " + std::to_string(*param_analog) +
           " analog samples per frame but only the header's " + std::to_string(analog_words) +
           " fit the data; using the header");
    }
  } else if (param_analog) {
    analog_words = *param_analog;
  }

  const std::size_t frame_bytes = (points * 4 + analog_words) * word_bytes;
  std::uint64_t frames = 0;
  if (frame_bytes == 0) {
    // No points and no analog samples: the file holds no frames of data.
    if (declared.value_or(0) > 0) {
      warn("POINT:FRAMES says " + format_count(*declared) +
           " but frames hold no point or analog data; 0 frames");
    }
  } else {
    const std::uint64_t held = avail / frame_bytes;
    if (!declared) {
      frames = held;
    } else if (*declared > held) {
      warn("file holds " + format_count(held) + " frames, " + format_count(*declared) +
           " declared; reading the " + format_count(held) + " present");
      frames = held;
    } else {
      frames = *declared;
    }
  }
  // frames * points * 4 words fit in the bytes present (or points == 0): bounded allocation.
  const std::vector<std::size_t> keep = choose_points(points);
  reserve_large(rec_, static_cast<std::size_t>(frames) * keep.size());
  rec_.resize(static_cast<std::size_t>(frames), keep.size());

  // Decode.
  const std::size_t chunk_frames =
      frame_bytes == 0 ? 1 : std::max<std::size_t>(1, kChunkBytes / frame_bytes);
  const float res_scale = static_cast<float>(abs_scale * unit_mm);
  const auto int_scale = static_cast<float>(abs_scale * unit_mm);
  const auto fmm = static_cast<float>(unit_mm);
  if (keep.empty()) {
    return std::move(rec_);
  }
  for (std::size_t f0 = 0; f0 < frames; f0 += chunk_frames) {
    const std::size_t nf =
        std::min<std::size_t>(chunk_frames, static_cast<std::size_t>(frames) - f0);
    const std::uint8_t* chunk = src_.view(data_off + f0 * frame_bytes, nf * frame_bytes);
    for (std::size_t df = 0; df < nf; ++df) {
      const std::uint8_t* frame = chunk + df * frame_bytes;
      const std::size_t f = f0 + df;
      for (std::size_t m = 0; m < keep.size(); ++m) {
        const std::uint8_t* p = frame + keep[m] * 4 * word_bytes;
        float x = 0.0F;
        float y = 0.0F;
        float z = 0.0F;
        std::int32_t w = 0;
        if (is_float) {
          x = c.f32(p);
          y = c.f32(p + 4);
          z = c.f32(p + 8);
          const float wf = c.f32(p + 12);
          if (!(wf >= 0.0F)) {  // negative or NaN
            continue;
          }
          w = wf >= 65535.0F ? 65535 : static_cast<std::int32_t>(std::lround(wf));
          if (w > 0x7FFF) {
            continue;  // as an int16 word this is negative: invalid
          }
          if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
            continue;
          }
          x *= fmm;
          y *= fmm;
          z *= fmm;
        } else {
          w = c.i16(p + 6);
          if (w < 0) {
            continue;
          }
          x = static_cast<float>(c.i16(p)) * int_scale;
          y = static_cast<float>(c.i16(p + 2)) * int_scale;
          z = static_cast<float>(c.i16(p + 4)) * int_scale;
        }
        if (opt_.zero_is_missing && x == 0.0F && y == 0.0F && z == 0.0F) {
          continue;
        }
        const std::size_t i = rec_.index(f, m);
        rec_.xyz_mm[3 * i] = x;
        rec_.xyz_mm[3 * i + 1] = y;
        rec_.xyz_mm[3 * i + 2] = z;
        const auto residual_code = static_cast<std::uint32_t>(w) & 0xFFU;
        rec_.states[i] = residual_code == 0 ? SampleState::kFilled : SampleState::kMeasured;
        rec_.residual_mm[i] = static_cast<float>(residual_code) * res_scale;
        rec_.camera_mask[i] =
            static_cast<std::uint8_t>((static_cast<std::uint32_t>(w) >> 8) & 0x7FU);
      }
    }
  }
  // Some writers (OptiTrack Motive exports, Kinetics Toolkit) store residual 0 for every point.
  // Read literally that would make a whole capture "filled"; a file with not one measured sample
  // carries no residual information at all, so its points are taken as measured.
  bool any_measured = false;
  bool any_filled = false;
  for (const SampleState s : rec_.states) {
    any_measured = any_measured || s == SampleState::kMeasured;
    any_filled = any_filled || s == SampleState::kFilled;
  }
  if (any_filled && !any_measured) {
    for (std::size_t i = 0; i < rec_.states.size(); ++i) {
      if (rec_.states[i] == SampleState::kFilled) {
        rec_.states[i] = SampleState::kMeasured;
        rec_.residual_mm[i] = -1.0F;
      }
    }
    warn("every point has residual 0 (the writer stored no residuals): read as measured");
  }
  return std::move(rec_);
}

}  // namespace

Recording read_c3d(const std::string& path, const C3dReadOptions& opt) {
  FileSource src(path);
  return Reader(src, path, opt).read();
}

Recording read_c3d_bytes(const std::uint8_t* data, std::size_t size,
                         const std::string& name_for_errors, const C3dReadOptions& opt) {
  if (data == nullptr && size > 0) {
    throw Error(name_for_errors + ": no data");
  }
  MemorySource src(data, size);
  return Reader(src, name_for_errors, opt).read();
}

}  // namespace host_sim::io
