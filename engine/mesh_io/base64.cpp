#include <algorithm>

#include "engine/mesh_io/detail.hpp"

namespace tendril::mesh_io_detail {

namespace {
constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

int decode_char(char ch) {
  if (ch >= 'A' && ch <= 'Z') return ch - 'A';
  if (ch >= 'a' && ch <= 'z') return ch - 'a' + 26;
  if (ch >= '0' && ch <= '9') return ch - '0' + 52;
  if (ch == '+') return 62;
  if (ch == '/') return 63;
  return -1;
}

bool is_space(char ch) { return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r'; }
}  // namespace

bool Base64Reader::refill() {
  int v[4];
  int n = 0, pad = 0;
  while (n < 4) {
    while (p_ < end_ && is_space(*p_)) ++p_;
    if (p_ >= end_) return false;
    char ch = *p_;
    if (ch == '=') {
      if (n < 2) return false;
      v[n++] = 0;
      ++pad;
    } else {
      int d = decode_char(ch);
      if (d < 0 || pad > 0) return false;
      v[n++] = d;
    }
    ++p_;
  }
  std::uint32_t bits = (static_cast<std::uint32_t>(v[0]) << 18) | (static_cast<std::uint32_t>(v[1]) << 12) |
                       (static_cast<std::uint32_t>(v[2]) << 6) | static_cast<std::uint32_t>(v[3]);
  buf_[0] = static_cast<unsigned char>(bits >> 16);
  buf_[1] = static_cast<unsigned char>(bits >> 8);
  buf_[2] = static_cast<unsigned char>(bits);
  buf_len_ = 3 - pad;
  buf_pos_ = 0;
  return true;
}

bool Base64Reader::read(std::size_t n, std::string& out) {
  out.reserve(out.size() + std::min<std::size_t>(n, static_cast<std::size_t>(end_ - p_) + 3));
  while (n > 0) {
    if (buf_pos_ >= buf_len_ && !refill()) return false;
    while (n > 0 && buf_pos_ < buf_len_) {
      out.push_back(static_cast<char>(buf_[buf_pos_++]));
      --n;
    }
  }
  return true;
}

std::string base64_encode(const void* data, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= n; i += 3) {
    std::uint32_t v = (std::uint32_t(b[i]) << 16) | (std::uint32_t(b[i + 1]) << 8) | b[i + 2];
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < n) {
    std::uint32_t v = std::uint32_t(b[i]) << 16;
    if (i + 1 < n) v |= std::uint32_t(b[i + 1]) << 8;
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < n ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace tendril::mesh_io_detail
