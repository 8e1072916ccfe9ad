#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "environments/canvas.h"
#include "environments/driver_set.h"
#include "environments/renderers.h"
#include "environments/video_writer.h"

namespace scalestudy::environments {
namespace {

TEST(CanvasTest, ShapesCoverTheirPixels) {
  Canvas canvas(40, 30);
  canvas.Fill({10, 20, 30});
  EXPECT_EQ(canvas.At(0, 0).g, 20);
  canvas.FillRect(5, 5, 15, 10, {255, 0, 0});
  EXPECT_EQ(canvas.At(10, 7).r, 255);
  EXPECT_EQ(canvas.At(20, 7).r, 10);
  canvas.FillCircle(30, 20, 5, {0, 255, 0});
  EXPECT_EQ(canvas.At(30, 20).g, 255);
  EXPECT_EQ(canvas.At(30, 27).g, 20);  // outside the radius
  // A 20 x 4 bar rotated by 90 degrees stands upright.
  canvas.FillRotatedRect(10, 20, 16, 2, M_PI / 2, {0, 0, 255});
  EXPECT_EQ(canvas.At(10, 14).b, 255);
  EXPECT_NE(canvas.At(16, 20).b, 255);
  Canvas text(30, 10);
  text.Text(1, 1, "A1", 1, {255, 255, 255});
  int lit = 0;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 30; ++x) lit += text.At(x, y).r > 128;
  EXPECT_GT(lit, 15);  // the glyphs of 'A' and '1' are drawn
  EXPECT_EQ(Canvas::TextWidth("abc", 2), 36);
}

std::string RunCommand(const std::string& command) {
  std::array<char, 256> buffer;
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  while (pipe && fgets(buffer.data(), buffer.size(), pipe.get())) out += buffer.data();
  return out;
}

std::string Probe(const std::string& path, const std::string& entries) {
  return RunCommand("ffprobe -v error -select_streams v:0 -count_frames -show_entries " + entries +
                    " -of default=noprint_wrappers=1 '" + path + "'");
}

class VideoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(CheckFfmpeg().ok()) << CheckFfmpeg().message();
    dir_ = std::filesystem::temp_directory_path() /
           ("scalestudy_video_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  void ExpectPlayableMp4(const std::string& mp4, const std::string& poster, int frames,
                         double seconds) {
    const std::string info = Probe(mp4, "stream=codec_name,pix_fmt,width,height,nb_read_frames");
    EXPECT_NE(info.find("codec_name=h264"), std::string::npos) << info;
    EXPECT_NE(info.find("pix_fmt=yuv420p"), std::string::npos) << info;
    EXPECT_NE(info.find("width=640"), std::string::npos) << info;
    EXPECT_NE(info.find("height=360"), std::string::npos) << info;
    EXPECT_NE(info.find("nb_read_frames=" + std::to_string(frames)), std::string::npos) << info;
    const double duration = std::stod(
        RunCommand("ffprobe -v error -show_entries format=duration -of csv=p=0 '" + mp4 + "'"));
    EXPECT_NEAR(duration, seconds, 0.05);
    EXPECT_LT(std::filesystem::file_size(mp4), 400u * 1024);
    // +faststart: the index (moov) comes before the media data (mdat).
    std::FILE* f = std::fopen(mp4.c_str(), "rb");
    std::string head(4096, '\0');
    head.resize(std::fread(head.data(), 1, head.size(), f));
    std::fclose(f);
    EXPECT_NE(head.find("moov"), std::string::npos);
    EXPECT_GT(std::filesystem::file_size(poster), 1000u);
    EXPECT_NE(RunCommand("ffprobe -v error -show_entries stream=width,height -of csv=p=0 '" +
                         poster + "'")
                  .find("640,360"),
              std::string::npos);
  }

  std::filesystem::path dir_;
};

TEST_F(VideoTest, DriverVideoIsPlayableH264) {
  DriverSetOptions options;
  options.size = 2;
  const DriverSet set = GenerateDriverSet(options).value();
  const std::string mp4 = (dir_ / "d.mp4").string(), poster = (dir_ / "d.jpg").string();
  ASSERT_TRUE(RenderDriverVideo(set.rollouts[0], mp4, poster).ok());
  ExpectPlayableMp4(mp4, poster, DriverFrameCount(), 5.0);
  EXPECT_EQ(DriverFrameCount(), 150);
}

TEST_F(VideoTest, FetchVideoDurationFollowsSpeed) {
  const FetchTrajectory fast{Drink::kMilk, 0, FetchRoute::kOver, 0.0, 1.0};
  const std::string mp4 = (dir_ / "f.mp4").string(), poster = (dir_ / "f.jpg").string();
  ASSERT_TRUE(RenderFetchVideo(fast, mp4, poster).ok());
  ExpectPlayableMp4(mp4, poster, 90, 3.0);
  EXPECT_EQ(FetchFrameCount({Drink::kMilk, 0, FetchRoute::kOver, 0.0, 0.0}), 180);  // 6 s
}

// The hit is shown: red appears on the frame after the first contact and not before.
TEST(FetchFrameTest, HitIsVisibleFromTheFirstContact) {
  const FetchTrajectory t{Drink::kWater, 0, FetchRoute::kOver, 0.0, 0.0};
  const double contact = FirstContact(t).value();
  const int frames = FetchFrameCount(t);
  auto red_pixels = [&](int frame) {
    Canvas canvas(kVideoWidth, kVideoHeight);
    DrawFetchFrame(t, frame, canvas);
    int red = 0;
    for (int y = 0; y < kVideoHeight; ++y)
      for (int x = 0; x < kVideoWidth; ++x) {
        const Color c = canvas.At(x, y);
        red += c.r > 200 && c.g < 60 && c.b < 60;
      }
    return red;
  };
  const int before = static_cast<int>(contact * (frames - 1)) - 2;
  EXPECT_EQ(red_pixels(before), 0);
  EXPECT_GT(red_pixels(frames - 1), 50);
}

// The page's overlays (renderers.h) hide no text: in the frames' text rows, the corners under
// the A / B badge and the Replay button are one plain colour, from the first frame to the last
// (a hit, whose "HIT!" is shown at the end).
TEST(FrameCornersTest, NoTextUnderThePagesBadgeOrReplayButton) {
  // The pixels of [x0, x1) x [y0, y1) that differ from its first.
  const auto marked = [](const Canvas& c, int x0, int y0, int x1, int y1) {
    int count = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const Color p = c.At(x, y), first = c.At(x0, y0);
        count += p.r != first.r || p.g != first.g || p.b != first.b;
      }
    return count;
  };
  DriverSetOptions options;
  options.size = 6;
  const DriverSet set = GenerateDriverSet(options).value();
  for (const auto& rollout : set.rollouts)
    for (int frame : {0, DriverFrameCount() - 1}) {
      Canvas canvas(kVideoWidth, kVideoHeight);
      DrawDriverFrame(rollout, frame, canvas);
      EXPECT_EQ(marked(canvas, 0, 0, kBadgeCornerWidth, 26), 0) << "driver frame " << frame;
    }
  const FetchTrajectory hit{Drink::kOrangeJuice, 0, FetchRoute::kOver, 0.0, 0.0};
  ASSERT_TRUE(FirstContact(hit).has_value());
  for (const FetchTrajectory& t :
       {hit, FetchTrajectory{Drink::kMilk, 1, FetchRoute::kBehind, 1.0, 1.0}}) {
    Canvas canvas(kVideoWidth, kVideoHeight);
    DrawFetchFrame(t, FetchFrameCount(t) - 1, canvas);
    EXPECT_EQ(marked(canvas, 0, 0, kBadgeCornerWidth, 30), 0);
    EXPECT_EQ(marked(canvas, kVideoWidth - kReplayCornerWidth, kVideoHeight - 26, kVideoWidth,
                     kVideoHeight),
              0);
  }
}

}  // namespace
}  // namespace scalestudy::environments
