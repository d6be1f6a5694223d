#pragma once
// Minimal PNG decoder for the browser test: 8-bit RGB/RGBA, non-interlaced (what Chromium's
// --screenshot writes). Chunk layout and the five scanline filters follow the PNG
// specification (W3C, 2003), sections 5 and 9; the zlib stream is inflated with zlib.
#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace needle::test {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes a pixel
  std::string error;              // empty on success
};

inline std::uint32_t ReadBigEndian32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

inline RgbImage DecodePng(const std::string& path) {
  RgbImage image;
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  constexpr std::uint8_t kSignature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
  if (file.size() < 8 || !std::equal(kSignature, kSignature + 8, file.begin())) {
    image.error = "not a PNG file";
    return image;
  }
  int bit_depth = 0, color_type = 0, interlace = 0;
  std::vector<std::uint8_t> idat;
  for (std::size_t pos = 8; pos + 12 <= file.size();) {
    const std::uint32_t length = ReadBigEndian32(&file[pos]);
    const std::string type(reinterpret_cast<const char*>(&file[pos + 4]), 4);
    const std::uint8_t* body = &file[pos + 8];
    if (pos + 12 + length > file.size()) break;
    if (type == "IHDR") {
      image.width = static_cast<int>(ReadBigEndian32(body));
      image.height = static_cast<int>(ReadBigEndian32(body + 4));
      bit_depth = body[8];
      color_type = body[9];
      interlace = body[12];
    } else if (type == "IDAT") {
      idat.insert(idat.end(), body, body + length);
    } else if (type == "IEND") {
      break;
    }
    pos += 12 + length;
  }
  const int channels = color_type == 2 ? 3 : color_type == 6 ? 4 : 0;
  if (bit_depth != 8 || channels == 0 || interlace != 0 || image.width <= 0 || image.height <= 0) {
    image.error = "unsupported PNG (need 8-bit RGB/RGBA, not interlaced)";
    return image;
  }
  const std::size_t stride = static_cast<std::size_t>(image.width) * channels;
  std::vector<std::uint8_t> raw((stride + 1) * static_cast<std::size_t>(image.height));
  uLongf raw_size = raw.size();
  if (uncompress(raw.data(), &raw_size, idat.data(), idat.size()) != Z_OK || raw_size != raw.size()) {
    image.error = "zlib could not inflate the image data";
    return image;
  }
  std::vector<std::uint8_t> prev(stride, 0), cur(stride);
  image.rgb.resize(static_cast<std::size_t>(image.width) * image.height * 3);
  for (int y = 0; y < image.height; ++y) {
    const std::uint8_t* line = &raw[static_cast<std::size_t>(y) * (stride + 1)];
    const int filter = line[0];
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<std::size_t>(channels) ? cur[i - channels] : 0;
      const int b = prev[i];
      const int c = i >= static_cast<std::size_t>(channels) ? prev[i - channels] : 0;
      int predictor = 0;
      switch (filter) {
        case 0: predictor = 0; break;
        case 1: predictor = a; break;
        case 2: predictor = b; break;
        case 3: predictor = (a + b) / 2; break;
        case 4: {  // Paeth
          const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          predictor = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
          break;
        }
        default: image.error = "bad PNG filter type"; return image;
      }
      cur[i] = static_cast<std::uint8_t>(line[1 + i] + predictor);
    }
    for (int x = 0; x < image.width; ++x) {
      for (int k = 0; k < 3; ++k) {
        image.rgb[(static_cast<std::size_t>(y) * image.width + x) * 3 + k] = cur[static_cast<std::size_t>(x) * channels + k];
      }
    }
    std::swap(prev, cur);
  }
  return image;
}

}  // namespace needle::test
