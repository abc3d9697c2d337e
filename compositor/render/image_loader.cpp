#include "compositor/render/image_loader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <system_error>

#include "systems/core/byte_source.hpp"

// The one place the reader's code is compiled: static, so it cannot clash with another copy of stb
// in a program that links us; only the two formats of 14496-1 Table 5 (0x6C JPEG, 0x6D PNG), and
// no FILE* reading, since files are read here with a size limit.
#define STBI_ONLY_PNG
#define STBI_ONLY_JPEG
#define STBI_NO_STDIO
// Zeroed allocations: stb leaves the coefficients of a progressive JPEG uninitialised where no
// scan reaches, which would put stale heap bytes into a texture.
#define STBI_MALLOC(size) std::calloc(1, size)
#define STBI_REALLOC(pointer, size) std::realloc(pointer, size)
#define STBI_FREE(pointer) std::free(pointer)
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

namespace m4f::compositor {

namespace {

using systems::Errc;
using systems::Error;
using systems::Result;
namespace fs = std::filesystem;

// 14496-1 Table 5, objectTypeIndication.
constexpr std::uint8_t kJpegObjectType = 0x6C;
constexpr std::uint8_t kPngObjectType = 0x6D;

Error image_error(Errc code, std::string message, const std::string& name) {
  Error error = systems::make_error(code, std::move(message));
  error.file = name;
  return error;
}

bool starts_with(std::span<const std::uint8_t> bytes, std::initializer_list<std::uint8_t> prefix) {
  return bytes.size() >= prefix.size() && std::equal(prefix.begin(), prefix.end(), bytes.begin());
}

std::uint32_t be16(std::span<const std::uint8_t> bytes, std::size_t at) {
  return std::uint32_t(bytes[at]) << 8 | bytes[at + 1];
}
std::uint32_t be32(std::span<const std::uint8_t> bytes, std::size_t at) {
  return be16(bytes, at) << 16 | be16(bytes, at + 2);
}

// The picture size a header claims, read before stb so that the limits are checked first (stb
// refuses sizes past its own bounds with a reason that the next format's probe overwrites).
struct HeaderSize {
  const char* format;
  std::uint32_t width = 0, height = 0;
  bool has_data = true;  // JPEG: a scan follows the frame header
};

// PNG §11.2.2: the IHDR chunk follows the signature.
std::optional<HeaderSize> png_size(std::span<const std::uint8_t> bytes) {
  if (!starts_with(bytes, {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'}) || bytes.size() < 24 ||
      std::memcmp(bytes.data() + 12, "IHDR", 4) != 0) {
    return std::nullopt;
  }
  return HeaderSize{"PNG", be32(bytes, 16), be32(bytes, 20)};
}

// ISO/IEC 10918-1 §B.2: the marker segments from SOI to EOI, through the entropy-coded data of
// each scan, where a 0xFF is followed by a stuffed 0x00 or RSTn (§B.1.1.5). The first frame
// header SOFn gives Y and X after its length and sample precision. Each DHT is checked as well
// (§B.2.4.2: at most 256 codes a table): stb 2.27 writes a table's code lengths into a 257-byte
// array without that check, and progressive files may carry a DHT between scans.
struct JpegWalk {
  std::optional<HeaderSize> frame_size;
  std::optional<std::size_t> bad_huffman_table;  // the byte where a table of over 256 codes starts
};

std::optional<JpegWalk> walk_jpeg(std::span<const std::uint8_t> bytes) {
  // SOI, after as many fill bytes as stb skips.
  std::size_t at = 0;
  while (at < bytes.size() && bytes[at] == 0xFF) ++at;
  if (at == 0 || at == bytes.size() || bytes[at] != 0xD8) return std::nullopt;
  ++at;
  JpegWalk walk;
  auto& frame_size = walk.frame_size;
  bool scan_after_frame = false;
  while (at + 4 <= bytes.size()) {
    if (bytes[at] != 0xFF) {  // entropy-coded data, or padding that decoders (stb too) skip
      ++at;
      continue;
    }
    const std::uint8_t marker = bytes[at + 1];
    if (marker == 0xFF) {  // fill byte (§B.1.1.2)
      ++at;
      continue;
    }
    if (marker == 0x00 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {  // stuffing, TEM, RSTn
      at += 2;
      continue;
    }
    if (marker == 0xD9) break;  // EOI: stb reads no further
    const std::size_t segment_end = std::min(bytes.size(), at + 2 + be16(bytes, at + 2));
    const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (frame && !frame_size) {
      if (at + 9 > bytes.size()) break;
      frame_size = HeaderSize{"JPEG", be16(bytes, at + 7), be16(bytes, at + 5), false};
    }
    if (marker == 0xDA && frame_size) scan_after_frame = true;
    if (marker == 0xC4) {
      // Tc/Th, then 16 counts of codes per length, then the values. Like stb, a table that starts
      // inside the segment is read whole, and bytes past the file read as zero.
      for (std::size_t table = at + 4; table < segment_end && !walk.bad_huffman_table;) {
        std::size_t codes = 0;
        for (std::size_t i = table + 1; i <= table + 16 && i < bytes.size(); ++i) codes += bytes[i];
        if (codes > 256) walk.bad_huffman_table = table;
        table += 17 + codes;
      }
    }
    at = std::max(segment_end, at + 4);
  }
  if (frame_size) frame_size->has_data = scan_after_frame;
  return walk;
}

// PNG §5.3: every chunk's length fits in what is left of the file, up to IEND. stb sizes its data
// buffer from a chunk's claimed length before reading it, so a few bytes claiming 2 GiB would
// allocate 2 GiB.
struct ChunkPastEnd {
  std::size_t offset;
  std::string type;
  std::uint32_t length;
  std::size_t remaining;
};

struct PngWalk {
  std::optional<ChunkPastEnd> past_end;
  // An empty IDAT is legal, but stb copies it into a buffer it has not allocated yet (a null
  // memcpy destination), so such chunks are left out before stb reads the file: their offsets.
  std::vector<std::size_t> empty_idats;
};

PngWalk walk_png(std::span<const std::uint8_t> bytes) {
  PngWalk walk;
  std::size_t at = 8;
  while (at < bytes.size()) {
    if (bytes.size() - at < 8) {
      walk.past_end = ChunkPastEnd{at, "", 0, bytes.size() - at};
      break;
    }
    const std::uint32_t length = be32(bytes, at);
    std::string type(reinterpret_cast<const char*>(bytes.data() + at + 4), 4);
    for (char& c : type) {
      if (c < 0x20 || c > 0x7E) c = '.';
    }
    const std::size_t remaining = bytes.size() - at - 8;
    if (std::uint64_t(length) + 4 > remaining) {
      walk.past_end = ChunkPastEnd{at, type, length, remaining};
      break;
    }
    if (type == "IEND") break;
    if (type == "IDAT" && length == 0) walk.empty_idats.push_back(at);
    at += 12 + std::size_t(length);
  }
  return walk;
}

// The file without the 12-byte chunks at `skipped`, in increasing order.
std::vector<std::uint8_t> without_chunks(std::span<const std::uint8_t> bytes, const std::vector<std::size_t>& skipped) {
  std::vector<std::uint8_t> kept;
  kept.reserve(bytes.size() - 12 * skipped.size());
  std::size_t from = 0;
  for (const std::size_t at : skipped) {
    kept.insert(kept.end(), bytes.begin() + std::ptrdiff_t(from), bytes.begin() + std::ptrdiff_t(at));
    from = at + 12;
  }
  kept.insert(kept.end(), bytes.begin() + std::ptrdiff_t(from), bytes.end());
  return kept;
}

struct StbFree {
  void operator()(stbi_uc* pixels) const { stbi_image_free(pixels); }
};

// ---------------------------------------------------------------------------------------------
// URLs (VRML97 §4.5.2, RFC 2396): what a URL string names once its fragment is gone.

struct Target {
  bool is_object = false;
  std::string path;  // file URLs
  std::uint16_t od_id = 0;
};

// RFC 2396 §3.1: scheme = alpha *( alpha | digit | "+" | "-" | "." ), before the first ':'. A
// relative path whose first segment holds a ':' must be written "./a:b".
std::optional<std::string> scheme_of(const std::string& url) {
  const auto colon = url.find(':');
  if (colon == std::string::npos || colon == 0) return std::nullopt;
  std::string scheme;
  for (std::size_t i = 0; i < colon; ++i) {
    const char c = url[i];
    const bool letter = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
    const bool other = (c >= '0' && c <= '9') || c == '+' || c == '-' || c == '.';
    if (!letter && (i == 0 || !other)) return std::nullopt;
    scheme += char(letter ? (c | 0x20) : c);
  }
  return scheme;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// RFC 2396 §2.4.1 escapes; a '%' not followed by two hex digits stays as it is.
std::string percent_decoded(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '%' && i + 2 < text.size() && hex_value(text[i + 1]) >= 0 && hex_value(text[i + 2]) >= 0) {
      out += char(hex_value(text[i + 1]) * 16 + hex_value(text[i + 2]));
      i += 2;
    } else {
      out += text[i];
    }
  }
  return out;
}

Result<std::uint16_t> od_number(const std::string& digits, const std::string& url) {
  std::uint32_t value = 0;
  if (digits.empty() || digits.size() > 5) return systems::make_error(Errc::Invalid, fmt::format("\"{}\" has no OD number", url));
  for (const char c : digits) {
    if (c < '0' || c > '9') return systems::make_error(Errc::Invalid, fmt::format("\"{}\" has no OD number", url));
    value = value * 10 + std::uint32_t(c - '0');
  }
  // ObjectDescriptorID is 10 bits (14496-1 §7.2.6.3).
  if (value == 0 || value > 1023) {
    return systems::make_error(Errc::Invalid, fmt::format("\"{}\": OD {} is outside 1..1023", url, value));
  }
  return std::uint16_t(value);
}

Result<Target> resolve(const std::string& url_with_fragment, const fs::path& base_folder) {
  const std::string url = url_with_fragment.substr(0, url_with_fragment.find('#'));
  if (url.empty()) return systems::make_error(Errc::Invalid, "the URL is empty");
  std::string path = url;
  if (const auto scheme = scheme_of(url)) {
    const std::string rest = url.substr(scheme->size() + 1);
    if (*scheme == "od") {
      M4F_TRY_ASSIGN(const auto od_id, od_number(rest, url));
      return Target{true, {}, od_id};
    }
    if (*scheme != "file") {
      return systems::make_error(Errc::Unsupported, fmt::format("\"{}:\" URLs are not fetched, only files and \"od:\"", *scheme));
    }
    path = rest;
    // RFC 1738 §3.10: file://host/path; only this machine's files.
    if (rest.starts_with("//")) {
      const auto slash = rest.find('/', 2);
      const std::string host = rest.substr(2, slash == std::string::npos ? std::string::npos : slash - 2);
      if (!host.empty() && host != "localhost") {
        return systems::make_error(Errc::Unsupported, fmt::format("file URL on host \"{}\": only local files are read", host));
      }
      path = slash == std::string::npos ? "/" : rest.substr(slash);
    }
  }
  path = percent_decoded(path);
  if (path.empty()) return systems::make_error(Errc::Invalid, "the URL names no file");
  const fs::path file(path);
  return Target{false, (file.is_absolute() ? file : base_folder / file).lexically_normal().string(), 0};
}

}  // namespace

// ---------------------------------------------------------------------------------------------

Result<RgbaImage> image_from_sfimage(const bifs::Image& image) {
  RgbaImage out;
  if (image.width == 0 || image.height == 0) {
    out.components = 0;
    return out;
  }
  if (image.components < 1 || image.components > 4) {
    return systems::make_error(Errc::Invalid, fmt::format("SFImage with {} components (1 to 4)", image.components));
  }
  const std::size_t count = std::size_t(image.width) * image.height;
  if (count > ImageLoader::kMaxPixels) {
    return systems::make_error(Errc::LimitExceeded, fmt::format("SFImage of {}x{} pixels is larger than the limit of {}",
                                                                image.width, image.height, ImageLoader::kMaxPixels));
  }
  if (image.pixels.size() != count * image.components) {
    return systems::make_error(Errc::Invalid, fmt::format("SFImage {}x{}x{} holds {} bytes, not {}", image.width, image.height,
                                                          image.components, image.pixels.size(), count * image.components));
  }
  out.width = image.width;
  out.height = image.height;
  out.components = image.components;
  out.pixels.resize(count * 4);
  const std::size_t n = image.components;
  for (std::size_t row = 0; row < image.height; ++row) {
    // SFImage rows run bottom-up (VRML97 §5.5), ours top-down.
    const std::uint8_t* from = image.pixels.data() + row * image.width * n;
    std::uint8_t* to = out.pixels.data() + (image.height - 1 - row) * std::size_t(image.width) * 4;
    for (std::size_t x = 0; x < image.width; ++x, from += n, to += 4) {
      const bool grey = n <= 2;
      to[0] = from[0];
      to[1] = grey ? from[0] : from[1];
      to[2] = grey ? from[0] : from[2];
      to[3] = n == 2 ? from[1] : n == 4 ? from[3] : 255;
    }
  }
  return out;
}

Result<RgbaImage> decode_image(std::span<const std::uint8_t> bytes, const std::string& name, const systems::Limits& limits) {
  if (bytes.size() > std::size_t(INT_MAX)) {
    return image_error(Errc::LimitExceeded, fmt::format("{} bytes of image are more than stb reads", bytes.size()), name);
  }
  const auto* data = bytes.data();
  int length = int(bytes.size());
  auto size = png_size(bytes);
  std::optional<std::size_t> bad_huffman_table;
  if (!size) {
    if (auto jpeg = walk_jpeg(bytes)) {
      size = jpeg->frame_size;
      bad_huffman_table = jpeg->bad_huffman_table;
    }
  }
  const char* format = size ? size->format : "image";
  if (size && (std::uint64_t(size->width) * size->height > ImageLoader::kMaxPixels || size->width > limits.max_texture_side ||
               size->height > limits.max_texture_side)) {
    return image_error(Errc::LimitExceeded,
                       fmt::format("{} of {}x{} pixels is larger than the limit of {} pixels and {} a side", format,
                                   size->width, size->height, ImageLoader::kMaxPixels, limits.max_texture_side),
                       name);
  }
  std::vector<std::uint8_t> png_kept;
  if (size && size->format == std::string_view("PNG")) {
    const PngWalk walk = walk_png(bytes);
    if (const auto& chunk = walk.past_end) {
      Error error = chunk->type.empty()
                        ? image_error(Errc::Truncated, fmt::format("PNG chunk header cut short: {} of 8 bytes", chunk->remaining), name)
                        : image_error(Errc::Truncated,
                                      fmt::format("PNG chunk \"{}\" claims {} bytes of data and CRC, {} remain", chunk->type,
                                                  std::uint64_t(chunk->length) + 4, chunk->remaining),
                                      name);
      error.bit_offset = std::uint64_t(chunk->offset) * 8;
      return error;
    }
    if (!walk.empty_idats.empty()) {
      png_kept = without_chunks(bytes, walk.empty_idats);
      data = png_kept.data();
      length = int(png_kept.size());
    }
  }
  if (bad_huffman_table) {
    Error error = image_error(Errc::Invalid, "JPEG Huffman table (DHT) of more than 256 codes", name);
    error.bit_offset = std::uint64_t(*bad_huffman_table) * 8;
    return error;
  }
  int width = 0, height = 0, components = 0;
  if (stbi_info_from_memory(data, length, &width, &height, &components) == 0) {
    return image_error(Errc::Invalid, fmt::format("not a PNG or JPEG header: {}", stbi_failure_reason()), name);
  }
  if (!size) return image_error(Errc::Invalid, fmt::format("no PNG IHDR or JPEG frame header in a {}x{} picture", width, height), name);
  if (!size->has_data) return image_error(Errc::Invalid, "JPEG frame header without a scan (SOS)", name);
  if (std::uint32_t(width) != size->width || std::uint32_t(height) != size->height) {
    return image_error(Errc::Invalid,
                       fmt::format("{} header of {}x{} pixels read as {}x{}", format, size->width, size->height, width, height),
                       name);
  }
  int decoded_width = 0, decoded_height = 0, decoded_components = 0;
  const std::unique_ptr<stbi_uc, StbFree> pixels(
      stbi_load_from_memory(data, length, &decoded_width, &decoded_height, &decoded_components, 4));
  if (pixels == nullptr) {
    return image_error(Errc::Invalid, fmt::format("cannot decode the {}: {}", format, stbi_failure_reason()), name);
  }
  // The decoder reads the same header; a second frame header must not change the size.
  if (decoded_width != width || decoded_height != height) {
    return image_error(Errc::Invalid,
                       fmt::format("{} header says {}x{}, the decoder gave {}x{}", format, width, height, decoded_width, decoded_height),
                       name);
  }
  RgbaImage image;
  image.width = std::uint32_t(width);
  image.height = std::uint32_t(height);
  image.components = std::uint8_t(std::clamp(components, 1, 4));
  image.pixels.assign(pixels.get(), pixels.get() + std::size_t(width) * std::size_t(height) * 4);
  return image;
}

// ---------------------------------------------------------------------------------------------

ImageLoader::ImageLoader(std::string scene_path, systems::Limits limits)
    : scene_path_(std::move(scene_path)), limits_(limits) {}

Result<RgbaImagePtr> ImageLoader::load(std::span<const bifs::Url> urls, const systems::demux::OdTable& objects) {
  if (urls.empty()) return systems::make_error(Errc::Invalid, "no URL to load an image from");
  std::vector<Error> errors;
  for (const auto& url : urls) {
    auto image = load_one(url, objects);
    if (image) return image;
    errors.push_back(std::move(image).error());
  }
  const auto shown = [](const bifs::Url& url) { return url.is_od ? fmt::format("od:{}", url.od_id) : url.url; };
  // One URL: its own error, placed at the URL.
  if (urls.size() == 1) {
    Error error = std::move(errors.front());
    const std::string where = fmt::format("url \"{}\"", shown(urls.front()));
    error.context = error.context.empty() ? where : where + " / " + error.context;
    return error;
  }
  // Several: the code of the URL preferred, and every URL's reason.
  std::string reasons;
  for (std::size_t i = 0; i < urls.size(); ++i) {
    reasons += fmt::format("{}\"{}\": {}", i == 0 ? "" : "; ", shown(urls[i]), errors[i].describe());
  }
  return systems::make_error(errors.front().code, fmt::format("none of {} URLs loads: {}", urls.size(), reasons),
                             Error::kNoOffset, "MFURL");
}

Result<RgbaImagePtr> ImageLoader::load_one(const bifs::Url& url, const systems::demux::OdTable& objects) {
  if (url.is_od) return load_object(url.od_id, objects);
  fs::path folder = fs::path(scene_path_).parent_path();
  if (folder.empty()) folder = ".";
  std::error_code failed;
  if (auto absolute = fs::absolute(folder, failed); !failed) folder = std::move(absolute);
  M4F_TRY_ASSIGN(const auto target, resolve(url.url, folder));
  if (target.is_object) return load_object(target.od_id, objects);
  return load_file(target.path);
}

Result<RgbaImagePtr> ImageLoader::load_file(const std::string& path) {
  if (const auto cached = cache_.find(path); cached != cache_.end()) return cached->second;
  const auto decode = [&]() -> Result<RgbaImagePtr> {
    M4F_TRY_ASSIGN(const auto bytes, systems::read_file(path, limits_.max_image_file_bytes));
    M4F_TRY_ASSIGN(auto image, decode_image(bytes, path, limits_));
    return RgbaImagePtr(std::make_shared<const RgbaImage>(std::move(image)));
  };
  return cache_.emplace(path, decode()).first->second;
}

Result<systems::demux::Demuxer*> ImageLoader::scene_file() {
  if (!demuxer_) demuxer_.emplace(systems::demux::Demuxer::open_file(scene_path_, limits_));
  if (!*demuxer_) return demuxer_->error();
  return &demuxer_->value();
}

Result<RgbaImagePtr> ImageLoader::load_object(std::uint16_t od_id, const systems::demux::OdTable& objects) {
  // The OD belongs to the scene, so its errors name the scene's file.
  const auto object_error = [&](Errc code, std::string message) { return image_error(code, std::move(message), scene_path_); };
  const auto* descriptor = objects.find(od_id);
  if (descriptor == nullptr) return object_error(Errc::Invalid, fmt::format("OD {} is not in the object descriptor table", od_id));
  if (descriptor->url) {
    return object_error(Errc::Unsupported, fmt::format("OD {} points to \"{}\", which is not fetched", od_id, *descriptor->url));
  }
  const auto es_ids = objects.stream_ids(od_id);
  if (es_ids.empty()) return object_error(Errc::Invalid, fmt::format("OD {} names no elementary stream", od_id));
  M4F_TRY_ASSIGN(auto* demuxer, scene_file());
  std::string others;
  for (const auto es_id : es_ids) {
    const auto* stream = demuxer->stream_by_es_id(es_id);
    if (stream == nullptr) {
      others += fmt::format(", ES {} is not a track of the file", es_id);
      continue;
    }
    const auto type = stream->esd.decoder_config.object_type_indication;
    if (type == kJpegObjectType || type == kPngObjectType) return load_stream(od_id, stream->esd);
    others += fmt::format(", ES {} has objectTypeIndication 0x{:02X}", es_id, type);
  }
  return object_error(Errc::Unsupported, fmt::format("OD {} names no JPEG (0x6C) or PNG (0x6D) stream{}", od_id, others));
}

Result<RgbaImagePtr> ImageLoader::load_stream(std::uint16_t od_id, const systems::od::EsDescriptor& stream) {
  const std::string key = fmt::format("od:{} ES {}", od_id, stream.es_id);
  if (const auto cached = cache_.find(key); cached != cache_.end()) return cached->second;
  const auto decode = [&]() -> Result<RgbaImagePtr> {
    M4F_TRY_ASSIGN(auto* demuxer, scene_file());
    const auto* info = demuxer->stream_by_es_id(stream.es_id);
    const auto& track = demuxer->movie().tracks.at(info->track_index);
    if (track.samples.sample_count == 0) {
      Error error = systems::make_error(Errc::Invalid, "the image stream has no access unit", Error::kNoOffset, key);
      error.file = scene_path_;
      return error;
    }
    // A still image stream carries its picture in its first access unit.
    const auto sample = systems::mp4::SampleCursor(track).next();
    std::vector<std::uint8_t> bytes;
    M4F_TRY(demuxer->reader().read_sample(track, sample, bytes));
    auto image = decode_image(bytes, scene_path_, limits_);
    if (!image) {
      Error error = std::move(image).error();
      error.context = key + " AU 1";
      error.bit_offset = sample.offset * 8;
      return error;
    }
    return RgbaImagePtr(std::make_shared<const RgbaImage>(std::move(*image)));
  };
  return cache_.emplace(key, decode()).first->second;
}

}  // namespace m4f::compositor
