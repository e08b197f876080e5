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
  // Filtered and deflated row by row, so that neither the filtered image nor a buffer of
  // compressBound's size is ever held whole.
  z_stream zs{};
  if (deflateInit(&zs, Z_DEFAULT_COMPRESSION) != Z_OK)
    throw std::runtime_error("EncodePngRgb8: zlib deflateInit failed");
  std::string compressed;
  std::string row_filtered(stride + 1, '\0');
  std::string out(1 << 16, '\0');
  const auto deflate_some = [&](const std::string* input, int flush) {
    if (input != nullptr) {
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(input->data()));
      zs.avail_in = static_cast<uInt>(input->size());
    }
    int status = Z_OK;
    do {
      zs.next_out = reinterpret_cast<Bytef*>(out.data());
      zs.avail_out = static_cast<uInt>(out.size());
      status = deflate(&zs, flush);
      if (status == Z_STREAM_ERROR) {
        deflateEnd(&zs);
        throw std::runtime_error("EncodePngRgb8: zlib deflate failed");
      }
      compressed.append(out.data(), out.size() - zs.avail_out);
    } while (zs.avail_out == 0 || (flush == Z_FINISH && status != Z_STREAM_END));
  };
  for (std::size_t y = 0; y < static_cast<std::size_t>(height); ++y) {
    row_filtered[0] = 2;
    const std::uint8_t* row = rgb.data() + y * stride;
    const std::uint8_t* row_above = y > 0 ? row - stride : nullptr;
    for (std::size_t i = 0; i < stride; ++i) {
      const std::uint8_t above = row_above != nullptr ? row_above[i] : 0;
      row_filtered[i + 1] = static_cast<char>(static_cast<std::uint8_t>(row[i] - above));
    }
    deflate_some(&row_filtered, Z_NO_FLUSH);
  }
  deflate_some(nullptr, Z_FINISH);
  deflateEnd(&zs);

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
