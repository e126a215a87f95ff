#include "png_writer.h"

#include <zlib.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>

#include "setup_error.h"

namespace ikinqp::sim {
namespace {

constexpr std::array<unsigned char, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

void put32(std::vector<unsigned char>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<unsigned char>(v >> s));
}

std::uint32_t get32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

void chunk(std::vector<unsigned char>& out, const char* type,
           const std::vector<unsigned char>& data) {
  put32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  // The CRC covers type and data, not the length.
  const uLong crc = crc32(0L, out.data() + start, static_cast<uInt>(out.size() - start));
  put32(out, static_cast<std::uint32_t>(crc));
}

}  // namespace

void write_png(const std::string& path, const Image& img) {
  const std::size_t row = static_cast<std::size_t>(img.width) * 3;
  if (img.width <= 0 || img.height <= 0 || img.rgb.size() != row * img.height) {
    throw SetupError(path + ": image has no pixels or the wrong size");
  }
  std::vector<unsigned char> raw;
  raw.reserve((row + 1) * img.height);
  for (int y = 0; y < img.height; ++y) {
    raw.push_back(0);  // filter: none
    const auto first = img.rgb.begin() + static_cast<std::ptrdiff_t>(row * y);
    raw.insert(raw.end(), first, first + static_cast<std::ptrdiff_t>(row));
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<unsigned char> packed(packed_size);
  if (compress2(packed.data(), &packed_size, raw.data(), static_cast<uLong>(raw.size()), 6) !=
      Z_OK) {
    throw SetupError(path + ": zlib compression failed");
  }
  packed.resize(packed_size);

  std::vector<unsigned char> out(kSignature.begin(), kSignature.end());
  std::vector<unsigned char> ihdr;
  put32(ihdr, static_cast<std::uint32_t>(img.width));
  put32(ihdr, static_cast<std::uint32_t>(img.height));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, filter set 0, no interlace
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", packed);
  chunk(out, "IEND", {});
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(out.data()), static_cast<std::streamsize>(out.size()));
  if (!f) throw SetupError(path + ": cannot write PNG");
}

Image read_png(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  const std::vector<unsigned char> in((std::istreambuf_iterator<char>(f)),
                                      std::istreambuf_iterator<char>());
  if (in.size() < 8 || std::memcmp(in.data(), kSignature.data(), 8) != 0) {
    throw SetupError(path + ": not a PNG");
  }
  Image img;
  std::vector<unsigned char> packed;
  for (std::size_t p = 8; p + 12 <= in.size();) {
    const std::uint32_t len = get32(&in[p]);
    if (p + 12 + len > in.size()) throw SetupError(path + ": truncated chunk");
    const std::string type(reinterpret_cast<const char*>(&in[p + 4]), 4);
    const unsigned char* data = &in[p + 8];
    if (type == "IHDR") {
      img.width = static_cast<int>(get32(data));
      img.height = static_cast<int>(get32(data + 4));
      if (data[8] != 8 || data[9] != 2 || data[12] != 0) throw SetupError(path + ": not 8-bit RGB");
    } else if (type == "IDAT") {
      packed.insert(packed.end(), data, data + len);
    }
    p += 12 + len;
  }
  const std::size_t row = static_cast<std::size_t>(img.width) * 3;
  std::vector<unsigned char> raw((row + 1) * img.height);
  uLongf raw_size = static_cast<uLongf>(raw.size());
  if (img.width <= 0 ||
      uncompress(raw.data(), &raw_size, packed.data(), static_cast<uLong>(packed.size())) != Z_OK ||
      raw_size != raw.size()) {
    throw SetupError(path + ": bad image data");
  }
  for (int y = 0; y < img.height; ++y) {
    if (raw[(row + 1) * y] != 0) throw SetupError(path + ": unsupported row filter");
    const auto first = raw.begin() + static_cast<std::ptrdiff_t>((row + 1) * y + 1);
    img.rgb.insert(img.rgb.end(), first, first + static_cast<std::ptrdiff_t>(row));
  }
  return img;
}

}  // namespace ikinqp::sim
