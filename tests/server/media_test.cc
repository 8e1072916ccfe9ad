// A study's clips for the web (media/): the MP4 box order read from bytes, each rule of
// CheckClips, the predicted wait against its closed form, and, with ffmpeg, probing real clips,
// the folder's cache, and `media prepare` turning clips that fail the rules into ones that pass.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "media/clip_check.h"
#include "media/clip_preparation.h"
#include "media/clip_probe.h"
#include "media/subprocess.h"
#include "test_study.h"

namespace scalestudy::testing {
namespace {

using media::ClipInfo;

// An MP4-like file of top-level boxes (type, payload size); a size of -1 writes a 64-bit header.
void WriteBoxes(const std::string& path, const std::vector<std::pair<std::string, int>>& boxes) {
  std::ofstream out(path, std::ios::binary);
  for (const auto& [type, payload] : boxes) {
    auto be = [&](std::uint64_t v, int n) {
      for (int i = n - 1; i >= 0; --i) out.put(static_cast<char>((v >> (8 * i)) & 0xff));
    };
    if (payload < 0) {  // largesize: size field 1, then 8 bytes
      be(1, 4);
      out << type;
      be(16 + 100, 8);
      out << std::string(100, '\0');
    } else {
      be(8 + payload, 4);
      out << type << std::string(payload, '\0');
    }
  }
}

TEST(MediaTest, TheIndexPlacementIsReadFromTheTopLevelBoxes) {
  const std::string dir = TempDir("media_boxes");
  const std::string file = dir + "/clip.mp4";
  WriteBoxes(file, {{"ftyp", 16}, {"moov", 300}, {"mdat", 5000}});
  auto first = media::ReadIndexPlacement(file);
  ASSERT_TRUE(first.has_value());
  EXPECT_TRUE(first->index_first);
  EXPECT_EQ(first->index_bytes, 308);
  WriteBoxes(file, {{"ftyp", 16}, {"free", 8}, {"mdat", -1}, {"moov", 40}});
  auto last = media::ReadIndexPlacement(file);
  ASSERT_TRUE(last.has_value());
  EXPECT_FALSE(last->index_first);
  EXPECT_EQ(last->index_bytes, 48);
  // A box that claims more than the file has: nothing after it is trusted.
  WriteBoxes(file, {{"ftyp", 16}, {"mdat", 10}});
  std::ofstream(file, std::ios::app | std::ios::binary) << std::string("\0\0\xff\xffmoov", 8);
  EXPECT_FALSE(media::ReadIndexPlacement(file)->index_first);
  WriteBoxes(file, {{"RIFF", 16}, {"moov", 8}});  // not an MP4
  EXPECT_FALSE(media::ReadIndexPlacement(file).has_value());
  EXPECT_FALSE(media::ReadIndexPlacement(dir + "/missing.mp4").has_value());
  std::filesystem::remove_all(dir);
}

ClipInfo WebReady() {
  ClipInfo c;
  c.codec = "h264";
  c.pixel_format = "yuv420p";
  c.width = 1280;
  c.height = 720;
  c.seconds = 5;
  c.kbps = 800;
  c.bytes = 500000;
  c.index_first = true;
  c.index_bytes = 10000;
  return c;
}

TEST(MediaTest, EachRuleNamesTheClipAndAWebReadySetHasNone) {
  std::vector<media::NamedClip> clips;
  for (int i = 0; i < 5; ++i) clips.push_back({"ok" + std::to_string(i) + ".mp4", WebReady()});
  EXPECT_TRUE(media::CheckClips(clips).empty());
  ClipInfo bad = WebReady();
  bad.codec = "hevc";
  bad.pixel_format = "yuv444p";
  bad.index_first = false;
  bad.width = 1920;
  bad.height = 1080;
  bad.kbps = 10400;
  bad.seconds = 5.5;
  clips.push_back({"phone.mov.mp4", bad});
  ClipInfo webm = WebReady();
  webm.index_first.reset();
  clips.push_back({"other.mp4", webm});
  const auto findings = media::CheckClips(clips);
  std::vector<std::string> kinds;
  for (const auto& f : findings) {
    EXPECT_TRUE(f.file == "phone.mov.mp4" || f.file == "other.mp4") << f.file;
    kinds.push_back(f.kind);
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"codec", "pixel_format", "index", "height", "bitrate",
                                             "duration", "frame_size", "container"}));
  EXPECT_NE(findings[4].problem.find("10400 kbit/s"), std::string::npos) << findings[4].problem;
  EXPECT_NE(findings[5].problem.find("lasts 5.50 s where the set's clips last 5.00 s"),
            std::string::npos);
  EXPECT_NE(findings[6].problem.find("1920x1080 where the set's clips are 1280x720"),
            std::string::npos);
  // Within the tolerance, a length is the set's.
  clips.resize(5);
  clips[0].clip.seconds = 5 + media::kDurationToleranceSeconds * 0.9;
  EXPECT_TRUE(media::CheckClips(clips).empty());
}

TEST(MediaTest, ThePredictedWaitIsRoundTripsPlusTheStartOfBothClipsOverTheLink) {
  ClipInfo a = WebReady(), b = WebReady();
  b.kbps = 1600;
  b.index_bytes = 20000;
  // (80 + 800 + 160 + 1600) kbit at 1600 kbit/s, two round trips.
  EXPECT_DOUBLE_EQ(
      media::PredictedPairWaitSeconds(a, b),
      0.30 + (80.0 + 800 * media::kStartBufferSeconds + 160 + 1600 * media::kStartBufferSeconds) /
                 1600);
  b.index_first = false;  // its index is fetched by one more request
  EXPECT_DOUBLE_EQ(
      media::PredictedPairWaitSeconds(a, b),
      0.45 + (80.0 + 800 * media::kStartBufferSeconds + 160 + 1600 * media::kStartBufferSeconds) /
                 1600);
}

TEST(MediaTest, AProgramGetsItsArgumentsAsTheyAre) {
  auto echoed = media::RunProgram({"printf", "%s|", "a b", "it's", "$HOME"});
  ASSERT_TRUE(echoed.ok());
  EXPECT_EQ(echoed->exit_code, 0);
  EXPECT_EQ(echoed->out, "a b|it's|$HOME|");
  auto failed = media::RunProgram({"sh", "-c", "echo oops >&2; exit 3"});
  ASSERT_TRUE(failed.ok());
  EXPECT_EQ(failed->exit_code, 3);
  EXPECT_EQ(failed->err, "oops\n");
  EXPECT_FALSE(media::RunProgram({"no-such-program-here"}).ok());
}

class MediaFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::system("ffmpeg -version >/dev/null 2>&1") != 0 ||
        std::system("ffprobe -version >/dev/null 2>&1") != 0)
      GTEST_SKIP() << "ffmpeg is not installed";
    dir_ = TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_ + "/lab clips");
  }
  void TearDown() override {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  // A one-second test pattern encoded with `codec_args` into "lab clips/<name>".
  void Make(const std::string& name, const std::string& size,
            const std::vector<std::string>& codec_args, double seconds = 1) {
    std::vector<std::string> argv = {"ffmpeg", "-loglevel",
                                     "error",  "-y",
                                     "-f",     "lavfi",
                                     "-i",     "testsrc=size=" + size + ":rate=10",
                                     "-t",     std::to_string(seconds)};
    argv.insert(argv.end(), codec_args.begin(), codec_args.end());
    argv.push_back(dir_ + "/lab clips/" + name);
    auto made = media::RunProgram(argv);
    ASSERT_TRUE(made.ok() && made->exit_code == 0) << (made.ok() ? made->err : "");
  }
  std::string dir_;
};

TEST_F(MediaFilesTest, ClipsAreProbedCachedAndPreparedIntoOnesThatPassEveryRule) {
  Make("good.mp4", "320x180",
       {"-c:v", "libx264", "-pix_fmt", "yuv420p", "-movflags", "+faststart"});
  Make("it's old.mp4", "320x180", {"-c:v", "mpeg4"});
  Make("tall.mp4", "640x360", {"-c:v", "libx264", "-pix_fmt", "yuv444p"}, 2);
  Make("camera.webm", "320x180", {"-c:v", "libvpx-vp9", "-deadline", "realtime"});
  const std::string in = dir_ + "/lab clips";

  auto good = media::ProbeClip(in + "/good.mp4");
  ASSERT_TRUE(good.ok()) << good.status().message();
  EXPECT_EQ(good->codec, "h264");
  EXPECT_EQ(good->pixel_format, "yuv420p");
  EXPECT_EQ(good->width, 320);
  EXPECT_EQ(good->height, 180);
  EXPECT_NEAR(good->seconds, 1.0, 0.05);
  EXPECT_EQ(good->index_first, true);
  EXPECT_GT(good->kbps, 0);
  EXPECT_EQ(good->bytes, static_cast<std::int64_t>(std::filesystem::file_size(in + "/good.mp4")));
  EXPECT_FALSE(media::ProbeClip(in + "/missing.mp4").ok());

  const std::vector<std::string> files = {"good.mp4", "it's old.mp4", "tall.mp4"};
  std::vector<int> progress;
  auto inspected = media::InspectClips(
      in, files, {.progress = [&](int done, int) { progress.push_back(done); }});
  ASSERT_TRUE(inspected.ok()) << inspected.status().message();
  EXPECT_EQ(inspected->probed, 3);
  EXPECT_EQ(progress, (std::vector<int>{1, 2, 3}));
  std::vector<std::string> problems;
  for (const auto& f : media::CheckClips(inspected->clips))
    problems.push_back(f.file + " " + f.kind);
  EXPECT_EQ(problems, (std::vector<std::string>{"it's old.mp4 codec", "it's old.mp4 index",
                                                "tall.mp4 pixel_format", "tall.mp4 index",
                                                "tall.mp4 duration", "tall.mp4 frame_size"}));
  // The second inspection reads the folder's cache; a changed file is probed again.
  EXPECT_EQ(media::InspectClips(in, files).value().probed, 0);
  Make("good.mp4", "320x180", {"-c:v", "libx264", "-pix_fmt", "yuv420p"});
  auto again = media::InspectClips(in, files).value();
  EXPECT_EQ(again.probed, 1);
  EXPECT_EQ(again.clips[0].clip.index_first, false);

  // Prepared copies (the webm too) pass every rule but the lengths and sizes given.
  const std::string out = dir_ + "/web";
  EXPECT_EQ(MediaCommand({"prepare", in, out, "--height", "180", "--jobs", "2"}), 0);
  std::vector<std::string> prepared;
  for (const auto& entry : std::filesystem::directory_iterator(out))
    prepared.push_back(entry.path().filename().string());
  std::sort(prepared.begin(), prepared.end());
  EXPECT_EQ(prepared,
            (std::vector<std::string>{"camera.jpg", "camera.mp4", "good.jpg", "good.mp4",
                                      "it's old.jpg", "it's old.mp4", "tall.jpg", "tall.mp4"}));
  auto web = media::InspectClips(out, {"camera.mp4", "good.mp4", "it's old.mp4", "tall.mp4"});
  ASSERT_TRUE(web.ok());
  ASSERT_EQ(web->clips.size(), 4u);
  problems.clear();
  for (const auto& f : media::CheckClips(web->clips)) problems.push_back(f.file + " " + f.kind);
  EXPECT_EQ(problems, (std::vector<std::string>{"tall.mp4 duration"}));
  EXPECT_EQ(web->clips[3].clip.height, 180);  // 360 scaled down to the cap
  EXPECT_EQ(web->clips[3].clip.width, 320);

  // Usage errors name the option; nothing is written over the originals.
  EXPECT_EQ(MediaCommand({"prepare", in, in}), 2);
  EXPECT_EQ(MediaCommand({"prepare", dir_ + "/nowhere", out}), 2);
  EXPECT_EQ(MediaCommand({"prepare", in, out, "--height", "181"}), 2);
  EXPECT_EQ(MediaCommand({"check", out}), 1);  // tall.mp4 is longer than the others
}

}  // namespace
}  // namespace scalestudy::testing
