#include "media/clip_probe.h"

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "media/subprocess.h"

namespace scalestudy::media {
namespace {

std::uint64_t BigEndian(const unsigned char* bytes, int n) {
  std::uint64_t value = 0;
  for (int i = 0; i < n; ++i) value = (value << 8) | bytes[i];
  return value;
}

double NumberIn(const nlohmann::json& object, const char* key) {
  if (!object.is_object() || !object.contains(key)) return 0;
  const nlohmann::json& v = object.at(key);
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) return std::strtod(v.get<std::string>().c_str(), nullptr);
  return 0;
}

}  // namespace

std::optional<IndexPlacement> ReadIndexPlacement(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  in.seekg(0, std::ios::end);
  const std::int64_t size = in.tellg();
  std::int64_t at = 0;
  std::optional<std::int64_t> moov_at, mdat_at;
  std::int64_t moov_bytes = 0;
  for (int box = 0; at + 8 <= size && box < 1000; ++box) {
    unsigned char header[16];
    in.seekg(at);
    if (!in.read(reinterpret_cast<char*>(header), 8)) break;
    std::uint64_t length = BigEndian(header, 4);
    const std::string type(reinterpret_cast<char*>(header + 4), 4);
    if (box == 0 && type != "ftyp") return std::nullopt;
    if (length == 1) {  // a 64-bit size follows the type
      if (!in.read(reinterpret_cast<char*>(header + 8), 8)) break;
      length = BigEndian(header + 8, 8);
    } else if (length == 0) {  // to the end of the file
      length = static_cast<std::uint64_t>(size - at);
    }
    if (length < 8 || length > static_cast<std::uint64_t>(size - at)) break;  // damaged
    if (type == "moov" && !moov_at) {
      moov_at = at;
      moov_bytes = static_cast<std::int64_t>(length);
    }
    if (type == "mdat" && !mdat_at) mdat_at = at;
    at += static_cast<std::int64_t>(length);
  }
  if (!moov_at && !mdat_at) return std::nullopt;
  // No moov read before the file ended (or broke off): the index is not first.
  return IndexPlacement{moov_at && (!mdat_at || *moov_at < *mdat_at), moov_bytes};
}

base::StatusOr<ClipInfo> ProbeClip(const std::string& path) {
  std::ifstream readable(path, std::ios::binary);
  if (!readable) return base::Status::Error(path + ": cannot read the file");
  auto probed = RunProgram({"ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
                            "stream=codec_name,pix_fmt,width,height:format=duration,bit_rate,size",
                            "-of", "json", path});
  if (!probed.ok())
    return base::Status::Error(probed.status().message() +
                               " (ffprobe comes with ffmpeg: apt-get install ffmpeg)");
  if (probed->exit_code != 0) {
    std::string why = probed->err.substr(0, probed->err.find('\n'));
    // "[mov,mp4,m4a,3gp,3g2,mj2 @ 0x55d...] moov atom not found": the words, not the address.
    if (why.starts_with("[") && why.find("] ") != std::string::npos)
      why.erase(0, why.find("] ") + 2);
    return base::Status::Error(path + ": not a video ffprobe can read" +
                               (why.empty() ? std::string() : " (" + why + ")"));
  }
  const nlohmann::json report = nlohmann::json::parse(probed->out, nullptr, false);
  if (!report.is_object() || !report.contains("streams") || !report["streams"].is_array() ||
      report["streams"].empty())
    return base::Status::Error(path + ": has no video stream");
  const nlohmann::json& stream = report["streams"][0];
  const nlohmann::json format = report.value("format", nlohmann::json::object());
  ClipInfo clip;
  clip.codec = stream.value("codec_name", "");
  clip.pixel_format = stream.value("pix_fmt", "");
  clip.width = stream.value("width", 0);
  clip.height = stream.value("height", 0);
  clip.seconds = NumberIn(format, "duration");
  clip.kbps = NumberIn(format, "bit_rate") / 1000;
  clip.bytes = static_cast<std::int64_t>(NumberIn(format, "size"));
  if (auto placement = ReadIndexPlacement(path)) {
    clip.index_first = placement->index_first;
    clip.index_bytes = placement->index_bytes;
  }
  return clip;
}

}  // namespace scalestudy::media
