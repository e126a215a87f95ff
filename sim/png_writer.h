// Minimal PNG encoder: 8-bit RGB, no interlace, zlib-deflated rows with filter 0.
#pragma once

#include <string>
#include <vector>

namespace ikinqp::sim {

struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;  // row-major from the top row, 3 bytes per pixel
};

// Throws SetupError naming the path when it cannot be written.
void write_png(const std::string& path, const Image& image);

// Reads back what write_png writes (for tests); throws SetupError on anything else.
Image read_png(const std::string& path);

}  // namespace ikinqp::sim
