#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>

#include "engine/mesh_io/detail.hpp"

namespace tendril::mesh_io_detail {

namespace {
bool is_space(char ch) { return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r' || ch == '\f' || ch == '\v'; }
}  // namespace

std::string read_file(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path + ": cannot open file");
  std::string data;
  char buf[1 << 16];
  std::size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, f.get())) > 0) data.append(buf, got);
  if (std::ferror(f.get())) throw InputError(path + ": cannot read file");
  return data;
}

bool parse_int(std::string_view t, std::int64_t& out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  return ec == std::errc() && p == t.data() + t.size();
}

bool parse_double(std::string_view t, double& out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  return ec == std::errc() && p == t.data() + t.size() && std::isfinite(out);
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

bool known_vtk_cell_type(std::int64_t t) {
  return (t >= 1 && t <= 16) || (t >= 21 && t <= 37) || t == 41 || t == 42 || t == 51 ||
         (t >= 60 && t <= 81);
}

bool region_array_name(std::string_view n) {
  for (const char* k : {"CellEntityIds", "gmsh:physical", "region", "regions", "tag", "tags", "material",
                        "MaterialIds", "physical", "gmsh:geometrical"}) {
    if (iequals(n, k)) return true;
  }
  return false;
}

std::size_t Cursor::line_of(std::size_t pos) const {
  pos = std::min(pos, data_.size());
  return 1 + static_cast<std::size_t>(std::count(data_.begin(), data_.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

void Cursor::fail_at(std::size_t pos, const std::string& msg) const {
  throw InputError(path_ + ":" + std::to_string(line_of(pos)) + ": " + msg);
}

void Cursor::fail_binary(std::size_t section_pos, const char* section, std::size_t offset,
                         const std::string& msg) const {
  fail_at(section_pos, std::string("binary ") + section + " data, byte offset " +
                           std::to_string(offset) + ": " + msg);
}

void Cursor::skip_space() {
  while (pos_ < data_.size() && is_space(data_[pos_])) ++pos_;
}

void Cursor::skip_line() {
  std::size_t nl = data_.find('\n', pos_);
  pos_ = nl == std::string_view::npos ? data_.size() : nl + 1;
}

std::string_view Cursor::line() {
  std::size_t start = pos_;
  skip_line();
  std::string_view l = data_.substr(start, pos_ - start);
  while (!l.empty() && (l.back() == '\n' || l.back() == '\r')) l.remove_suffix(1);
  return l;
}

std::string_view Cursor::token() {
  skip_space();
  tok_pos_ = pos_;
  std::size_t start = pos_;
  while (pos_ < data_.size() && !is_space(data_[pos_])) ++pos_;
  return data_.substr(start, pos_ - start);
}

std::string_view Cursor::expect_token(const char* what) {
  std::string_view t = token();
  if (t.empty()) fail(std::string("unexpected end of file, expected ") + what);
  return t;
}

void Cursor::expect_word(std::string_view word) {
  std::string_view t = token();
  if (!iequals(t, word)) {
    fail("expected '" + std::string(word) + "'" +
         (t.empty() ? std::string(" before the end of the file") : ", found '" + std::string(t.substr(0, 40)) + "'"));
  }
}

std::int64_t Cursor::read_int(const char* what) {
  std::string_view t = expect_token(what);
  std::int64_t v;
  if (!parse_int(t, v)) fail("bad integer '" + std::string(t.substr(0, 40)) + "' for " + what);
  return v;
}

std::int64_t Cursor::read_int(const char* what, std::int64_t lo, std::int64_t hi) {
  std::int64_t v = read_int(what);
  if (v < lo || v > hi) {
    fail(std::string(what) + " " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " +
         std::to_string(hi) + "]");
  }
  return v;
}

double Cursor::read_double(const char* what) {
  std::string_view t = expect_token(what);
  double v;
  if (!parse_double(t, v)) fail("bad number '" + std::string(t.substr(0, 40)) + "' for " + what);
  return v;
}

const char* Cursor::take_bytes(std::size_t n, const char* section, std::size_t section_pos) {
  if (n > data_.size() - pos_) {
    fail_binary(section_pos, section, pos_,
                "truncated: needs " + std::to_string(n) + " bytes, only " +
                    std::to_string(data_.size() - pos_) + " left");
  }
  const char* p = data_.data() + pos_;
  pos_ += n;
  return p;
}

std::string_view LineTokens::next() {
  while (i_ < line_.size() && is_space(line_[i_])) ++i_;
  std::size_t start = i_;
  while (i_ < line_.size() && !is_space(line_[i_])) ++i_;
  return line_.substr(start, i_ - start);
}

std::string_view LineTokens::rest() {
  empty();  // skips the blanks
  std::string_view r = line_.substr(i_);
  while (!r.empty() && is_space(r.back())) r.remove_suffix(1);
  i_ = line_.size();
  return r;
}

bool LineTokens::empty() {
  while (i_ < line_.size() && is_space(line_[i_])) ++i_;
  return i_ >= line_.size();
}

std::int64_t LineTokens::next_int(const char* what) {
  std::string_view t = next();
  if (t.empty()) fail(std::string("line ends early, expected ") + what);
  std::int64_t v;
  if (!parse_int(t, v)) fail("bad integer '" + std::string(t.substr(0, 40)) + "' for " + what);
  return v;
}

double LineTokens::next_double(const char* what) {
  std::string_view t = next();
  if (t.empty()) fail(std::string("line ends early, expected ") + what);
  double v;
  if (!parse_double(t, v)) fail("bad number '" + std::string(t.substr(0, 40)) + "' for " + what);
  return v;
}

void IdMap::reserve(std::size_t n, std::size_t file_bytes) {
  limit_ = std::max<std::size_t>(std::min(4 * n + 1024, file_bytes), 1 << 16);
}

bool IdMap::add(std::int64_t id, std::int32_t index) {
  if (id >= 0 && static_cast<std::uint64_t>(id) < limit_) {
    if (static_cast<std::size_t>(id) >= dense_.size()) {
      dense_.resize(std::min<std::size_t>(limit_, std::max<std::size_t>(2 * dense_.size(), static_cast<std::size_t>(id) + 1)), -1);
    }
    if (dense_[id] != -1) return false;
    dense_[id] = index;
    return true;
  }
  return sparse_.emplace(id, index).second;
}

}  // namespace tendril::mesh_io_detail
