#include "media/clip_check.h"

#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

namespace scalestudy::media {
namespace {

using nlohmann::json;

constexpr char kCacheFile[] = ".scalestudy-media.json";
constexpr int kCacheVersion = 1;

std::string Fixed(double value, int digits) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

std::string FrameSize(const ClipInfo& c) {
  return std::to_string(c.width) + "x" + std::to_string(c.height);
}

// The most common value of `key` over the clips (the set's usual one).
template <typename Key>
Key MostCommon(const std::vector<NamedClip>& clips, Key (*key)(const ClipInfo&)) {
  std::map<Key, int> counts;
  for (const auto& c : clips) ++counts[key(c.clip)];
  return std::max_element(counts.begin(), counts.end(),
                          [](const auto& a, const auto& b) { return a.second < b.second; })
      ->first;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
}

// Seconds (one clip's share of the link) of data before `c` can play.
double StartKilobits(const ClipInfo& c) {
  return c.index_bytes * 8.0 / 1000 + c.kbps * kStartBufferSeconds;
}

// The file's identity for the cache: size and modification time in nanoseconds.
std::string Stamp(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return "";
  return std::to_string(st.st_size) + ":" + std::to_string(st.st_mtim.tv_sec) + "." +
         std::to_string(st.st_mtim.tv_nsec);
}

json ToJson(const ClipInfo& c) {
  return {{"codec", c.codec},
          {"pixel_format", c.pixel_format},
          {"width", c.width},
          {"height", c.height},
          {"seconds", c.seconds},
          {"kbps", c.kbps},
          {"bytes", c.bytes},
          {"index_first", c.index_first ? json(*c.index_first) : json()},
          {"index_bytes", c.index_bytes}};
}

std::optional<ClipInfo> FromJson(const json& j) {
  try {
    ClipInfo c;
    c.codec = j.at("codec");
    c.pixel_format = j.at("pixel_format");
    c.width = j.at("width");
    c.height = j.at("height");
    c.seconds = j.at("seconds");
    c.kbps = j.at("kbps");
    c.bytes = j.at("bytes");
    if (!j.at("index_first").is_null()) c.index_first = j.at("index_first").get<bool>();
    c.index_bytes = j.at("index_bytes");
    return c;
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

}  // namespace

std::vector<ClipFinding> CheckClips(const std::vector<NamedClip>& clips) {
  std::vector<ClipFinding> findings;
  if (clips.empty()) return findings;
  const std::string usual_size =
      MostCommon<std::string>(clips, [](const ClipInfo& c) { return FrameSize(c); });
  std::vector<double> lengths;
  for (const auto& c : clips) lengths.push_back(c.clip.seconds);
  const double usual_length = Median(lengths);
  for (const auto& [file, c] : clips) {
    auto add = [&, &file = file](const char* kind, std::string problem) {
      findings.push_back({file, kind, std::move(problem)});
    };
    if (c.codec != "h264")
      add("codec", "codec " + c.codec +
                       ": browsers play H.264 everywhere (Safari and some "
                       "Firefox systems play nothing else)");
    if (c.pixel_format != "yuv420p")
      add("pixel_format", "pixel format " + c.pixel_format +
                              ": browsers decode yuv420p (Chrome and Firefox show nothing for "
                              "most others)");
    if (!c.index_first.has_value())
      add("container", "not an MP4 file: the pages serve <id>.mp4 as video/mp4");
    else if (!*c.index_first)
      add("index",
          "the index (moov) is after the data: a browser must fetch the end of the "
          "file before it can play (ffmpeg's -movflags +faststart puts it first)");
    if (c.height > kMaxWebHeight)
      add("height", std::to_string(c.height) + " px high: a side-by-side video needs at most " +
                        std::to_string(kMaxWebHeight));
    if (c.kbps > kMaxWebKbps)
      add("bitrate", Fixed(c.kbps, 0) + " kbit/s: at " + Fixed(kSlowLinkKbps / 1000, 1) +
                         " Mbit/s a pair of such clips waits about " +
                         Fixed(PredictedPairWaitSeconds(c, c), 1) + " s before it plays");
    if (std::abs(c.seconds - usual_length) > kDurationToleranceSeconds)
      add("duration", "lasts " + Fixed(c.seconds, 2) + " s where the set's clips last " +
                          Fixed(usual_length, 2) + " s: a synced pair would end apart");
    if (FrameSize(c) != usual_size)
      add("frame_size", FrameSize(c) + " where the set's clips are " + usual_size +
                            ": a pair would show two sizes side by side");
  }
  return findings;
}

double PredictedPairWaitSeconds(const ClipInfo& a, const ClipInfo& b) {
  // The request and the range request after the index; one more for an index at the end.
  const int trips = 2 + ((a.index_first.value_or(false) && b.index_first.value_or(false)) ? 0 : 1);
  return trips * kSlowLinkRoundTripSeconds + (StartKilobits(a) + StartKilobits(b)) / kSlowLinkKbps;
}

namespace {

// The probe cache of `dir` (kCacheFile): the clips probed before, by file name; empty when there is
// none or it is of another version.
json ReadProbeCache(const std::string& cache_path) {
  json cache = json::parse(std::ifstream(cache_path), nullptr, false);
  if (!cache.is_object() || cache.value("version", 0) != kCacheVersion ||
      !cache.contains("clips") || !cache["clips"].is_object())
    return json::object();
  return cache["clips"];
}

// Best effort: a read-only folder is probed again next time.
void WriteProbeCache(const std::string& cache_path, const json& clips) {
  std::error_code error;
  const std::string partial = cache_path + ".partial";
  {
    std::ofstream out(partial);
    out << json{{"version", kCacheVersion}, {"clips", clips}}.dump() << "\n";
    if (!out) error = std::make_error_code(std::errc::io_error);
  }
  if (!error) std::filesystem::rename(partial, cache_path, error);
  if (error) std::filesystem::remove(partial, error);
}

// Probes `files[i]` of `dir` for every i in `to_probe` into `results`, in parallel, with progress.
void ProbeInParallel(const std::string& dir, const std::vector<std::string>& files,
                     const std::vector<size_t>& to_probe, const InspectionOptions& options,
                     std::vector<std::optional<base::StatusOr<ClipInfo>>>& results) {
  const int total = static_cast<int>(to_probe.size());
  std::atomic<size_t> next{0};
  int done = 0;
  std::mutex progress_mutex;  // guards done
  auto work = [&] {
    for (size_t k = next++; k < to_probe.size(); k = next++) {
      const size_t i = to_probe[k];
      results[i] = ProbeClip(dir + "/" + files[i]);
      std::lock_guard lock(progress_mutex);  // counted under the lock: reported in order
      ++done;
      if (options.progress) options.progress(done, total);
    }
  };
  const int threads = std::clamp(
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency()),
      1, std::max(1, total));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

}  // namespace

base::StatusOr<Inspection> InspectClips(const std::string& dir,
                                        const std::vector<std::string>& files,
                                        const InspectionOptions& options) {
  const std::string cache_path = dir + "/" + kCacheFile;
  const json cached = ReadProbeCache(cache_path);
  // What the cache has is taken as it is; the rest is probed.
  std::vector<std::optional<base::StatusOr<ClipInfo>>> results(files.size());
  std::vector<std::string> stamps(files.size());
  std::vector<size_t> to_probe;
  for (size_t i = 0; i < files.size(); ++i) {
    stamps[i] = Stamp(dir + "/" + files[i]);
    if (cached.contains(files[i]) && cached[files[i]].value("stamp", "") == stamps[i])
      if (auto clip = FromJson(cached[files[i]])) results[i] = *clip;
    if (!results[i]) to_probe.push_back(i);
  }
  ProbeInParallel(dir, files, to_probe, options, results);

  Inspection inspection;
  inspection.probed = static_cast<int>(to_probe.size());
  json fresh = json::object();
  for (size_t i = 0; i < files.size(); ++i) {
    const auto& result = *results[i];
    if (!result.ok()) {
      // ffprobe missing makes every file fail alike: that is the caller's error, not a finding.
      if (result.status().message().find("cannot run ffprobe") != std::string::npos)
        return result.status();
      std::string why = result.status().message();  // "<path>: why", the path said once
      if (why.starts_with(dir + "/" + files[i] + ": "))
        why.erase(0, dir.size() + files[i].size() + 3);
      inspection.unreadable.push_back({files[i], "unreadable", why});
      continue;
    }
    inspection.clips.push_back({files[i], *result});
    json entry = ToJson(*result);
    entry["stamp"] = stamps[i];
    fresh[files[i]] = entry;
  }
  if (inspection.probed > 0) WriteProbeCache(cache_path, fresh);
  return inspection;
}

std::string PredictedWaitLine(const std::string& dir, const Inspection& inspection) {
  std::vector<double> waits;
  const auto& clips = inspection.clips;
  for (size_t i = 0; i < clips.size(); ++i)
    for (size_t j = i + 1; j < clips.size(); ++j)
      waits.push_back(PredictedPairWaitSeconds(clips[i].clip, clips[j].clip));
  if (waits.empty()) return dir + ": no pair of clips to predict a wait for";
  return dir + ": predicted wait before a pair plays at " + Fixed(kSlowLinkKbps / 1000, 1) +
         " Mbit/s: median " + Fixed(Median(waits), 1) + " s, slowest " +
         Fixed(*std::max_element(waits.begin(), waits.end()), 1) + " s";
}

std::vector<std::string> DescribeFindings(const std::string& dir, const Inspection& inspection,
                                          const std::vector<ClipFinding>& findings,
                                          size_t per_problem) {
  std::vector<std::string> lines;
  std::map<std::string, size_t> shown, of_kind;
  for (const auto& f : findings) ++of_kind[f.kind];
  for (const auto& f : findings) {
    if (shown[f.kind]++ < per_problem) lines.push_back(dir + "/" + f.file + ": " + f.problem);
    if (shown[f.kind] == per_problem + 1)
      lines.push_back("... and " + std::to_string(of_kind[f.kind] - per_problem) +
                      " more clips with this problem (" + f.kind + ")");
  }
  if (findings.empty()) return lines;
  std::set<std::string> kinds;
  for (const auto& f : findings) kinds.insert(f.kind);
  if (inspection.clips.size() >= 2) lines.push_back(PredictedWaitLine(dir, inspection));
  const bool preparable = kinds.count("unreadable") || kinds.count("codec") ||
                          kinds.count("pixel_format") || kinds.count("container") ||
                          kinds.count("index") || kinds.count("height") || kinds.count("bitrate");
  if (preparable)
    lines.push_back(dir + ": make web-ready copies with: scalestudy media prepare " + dir +
                    " NEW_FOLDER --height 720 (docs/operations.md, section 1)");
  if (kinds.count("duration"))
    lines.push_back(dir + ": give every clip one length (render or trim them alike)");
  if (kinds.count("frame_size"))
    lines.push_back(dir +
                    ": give every clip one frame size (media prepare --height H makes "
                    "each clip taller than H exactly H high)");
  return lines;
}

}  // namespace scalestudy::media
