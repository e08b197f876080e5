#include "png_encoder.hpp"

#include <zlib.h>

#include <stdexcept>

namespace raslam::map_io::internal {
namespace {

void AppendBigEndian32(std::uint32_t value, std::string* out) {
  for (int shift = 24; shift >= 0; shift -= 8) {
    out->push_back(static_cast<char>((value >> shift) & 0xffu));
  }
}

// A chunk: length, type, data, CRC-32 of type and data (PNG spec, section 5.3).
void AppendChunk(const char type[4], const std::string& data, std::string* out) {
  AppendBigEndian32(static_cast<std::uint32_t>(data.size()), out);
  const std::size_t type_at = out->size();
  out->append(type, 4);
  out->append(data);
  const auto* bytes = reinterpret_cast<const Bytef*>(out->data() + type_at);
  const uLong crc = crc32(crc32(0L, Z_NULL, 0), bytes, static_cast<uInt>(4 + data.size()));
  AppendBigEndian32(static_cast<std::uint32_t>(crc), out);
}

}  // namespace

std::string EncodePngRgb8(int width, int height, const std::vector<std::uint8_t>& rgb) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3) {
    throw std::invalid_argument("EncodePngRgb8: pixel buffer does not match the image size");
  }
  const std::size_t stride = static_cast<std::size_t>(width) * 3;
  // Every row with filter type 2 (Up): the byte minus the byte above; maps are mostly runs.
  std::string filtered;
  filtered.reserve((stride + 1) * static_cast<std::size_t>(height));
  for (std::size_t y = 0; y < static_cast<std::size_t>(height); ++y) {
    filtered.push_back(2);
    const std::uint8_t* row = rgb.data() + y * stride;
    const std::uint8_t* row_above = y > 0 ? row - stride : nullptr;
    for (std::size_t i = 0; i < stride; ++i) {
      const std::uint8_t above = row_above != nullptr ? row_above[i] : 0;
      filtered.push_back(static_cast<char>(static_cast<std::uint8_t>(row[i] - above)));
    }
  }
  uLongf compressed_size = compressBound(static_cast<uLong>(filtered.size()));
  std::string compressed(compressed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(compressed.data()), &compressed_size,
                reinterpret_cast<const Bytef*>(filtered.data()), static_cast<uLong>(filtered.size()),
                Z_DEFAULT_COMPRESSION) != Z_OK) {
    throw std::runtime_error("EncodePngRgb8: zlib compress2 failed");
  }
  compressed.resize(compressed_size);

  std::string header;
  AppendBigEndian32(static_cast<std::uint32_t>(width), &header);
  AppendBigEndian32(static_cast<std::uint32_t>(height), &header);
  header.push_back(8);  // bit depth
  header.push_back(2);  // colour type: RGB
  header.push_back(0);  // compression: deflate
  header.push_back(0);  // filter method 0
  header.push_back(0);  // no interlace

  std::string png("\x89PNG\r\n\x1a\n", 8);
  AppendChunk("IHDR", header, &png);
  AppendChunk("IDAT", compressed, &png);
  AppendChunk("IEND", std::string(), &png);
  return png;
}

}  // namespace raslam::map_io::internal
