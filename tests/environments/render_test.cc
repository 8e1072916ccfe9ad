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

}  // namespace
}  // namespace scalestudy::environments
