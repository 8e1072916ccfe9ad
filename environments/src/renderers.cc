#include "environments/renderers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "environments/video_writer.h"

namespace scalestudy::environments {
namespace {

constexpr Color kGrass{96, 148, 84};
constexpr Color kAsphalt{70, 72, 78};
constexpr Color kMarking{235, 235, 235};
constexpr Color kRobot{245, 140, 30};
constexpr Color kOther{240, 240, 240};
constexpr Color kOutline{25, 25, 30};
constexpr Color kText{250, 250, 250};

constexpr double kPixelsPerUnit = 250.0;
constexpr double kRobotScreenX = 200.0;
constexpr double kRoadCentreY = 180.0;
constexpr double kCarLength = 0.12;
constexpr double kCarWidth = 0.065;

CarState Lerp(const CarState& a, const CarState& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.theta + t * (b.theta - a.theta),
          a.v + t * (b.v - a.v)};
}

// The state at time `seconds`; step k of the rollout is at (k + 1) * dt, the start at 0.
DriverStep StateAt(const std::vector<DriverStep>& rollout, double seconds) {
  const double position = seconds / DriverScenario::kDt;
  const int k =
      std::clamp(static_cast<int>(std::floor(position)), 0, static_cast<int>(rollout.size()));
  const double t = std::clamp(position - k, 0.0, 1.0);
  const DriverStep start{DriverScenario::RobotStart(), DriverScenario::OtherStart()};
  const DriverStep& a = k == 0 ? start : rollout[k - 1];
  const DriverStep& b = k < static_cast<int>(rollout.size()) ? rollout[k] : rollout.back();
  return {Lerp(a.robot, b.robot, t), Lerp(a.other, b.other, t)};
}

// The camera: along the road it follows the robot; across it, it stays on the road until the
// robot is more than kLateralDeadZone from the road's centre, then follows it.
constexpr double kLateralDeadZone = 0.5;

struct Camera {
  double y;  // world y at screen x = kRobotScreenX
  double x;  // world x at screen y = kRoadCentreY
  double ScreenX(double world_y) const { return kRobotScreenX + (world_y - y) * kPixelsPerUnit; }
  double ScreenY(double world_x) const { return kRoadCentreY + (world_x - x) * kPixelsPerUnit; }
};

Camera CameraFor(const CarState& robot) {
  const double excess = std::abs(robot.x) - kLateralDeadZone;
  return {robot.y, excess > 0 ? std::copysign(excess, robot.x) : 0.0};
}

void DrawCar(Canvas& canvas, const CarState& car, const Camera& camera, Color body) {
  const double sx = camera.ScreenX(car.y);
  const double sy = camera.ScreenY(car.x);
  const double angle = car.theta - std::numbers::pi / 2;  // screen angle of the heading
  const double length = kCarLength * kPixelsPerUnit, width = kCarWidth * kPixelsPerUnit;
  canvas.FillRotatedRect(sx, sy, length + 3, width + 3, angle, kOutline);
  canvas.FillRotatedRect(sx, sy, length, width, angle, body);
  // Windscreen towards the front, so the heading is visible.
  const double fx = sx + 0.18 * length * std::cos(angle), fy = sy - 0.18 * length * std::sin(angle);
  canvas.FillRotatedRect(fx, fy, 0.16 * length, 0.8 * width, angle, Color{60, 80, 110});
}

}  // namespace

int DriverFrameCount() {
  return static_cast<int>(
      std::lround(DriverScenario::kSteps * DriverScenario::kDt * VideoWriter::kFps));
}

namespace {

// The road along the robot's lane: asphalt, its edges, the dashed lane lines fixed to it (they move
// as the camera follows the robot) and distance marks every 0.5 units beside it.
void DrawRoad(const Camera& camera, Canvas& canvas) {
  const double camera_y = camera.y;
  const double road_y = camera.ScreenY(0.0);
  const double half_road = 1.5 * DriverScenario::kLaneWidth * kPixelsPerUnit;
  canvas.FillRect(0, road_y - half_road, canvas.width(), road_y + half_road, kAsphalt);
  canvas.FillRect(0, road_y - half_road - 3, canvas.width(), road_y - half_road, kMarking);
  canvas.FillRect(0, road_y + half_road, canvas.width(), road_y + half_road + 3, kMarking);
  const double dash = 0.1, period = 0.2;
  const double first = std::floor((camera_y - kRobotScreenX / kPixelsPerUnit) / period) * period;
  for (double y = first; (y - camera_y) * kPixelsPerUnit + kRobotScreenX < canvas.width() + 50;
       y += period) {
    const double x0 = kRobotScreenX + (y - camera_y) * kPixelsPerUnit;
    for (double lane_line : {-0.5 * DriverScenario::kLaneWidth, 0.5 * DriverScenario::kLaneWidth}) {
      const double ly = camera.ScreenY(lane_line);
      canvas.FillRect(x0, ly - 1.5, x0 + dash * kPixelsPerUnit, ly + 1.5, kMarking);
    }
  }
  for (double y = std::floor(camera_y / 0.5 - 2) * 0.5; y < camera_y + 2.0; y += 0.5) {
    const double x = kRobotScreenX + (y - camera_y) * kPixelsPerUnit;
    canvas.FillRect(x - 1, road_y + half_road + 6, x + 1, road_y + half_road + 18, kMarking);
    char label[16];
    std::snprintf(label, sizeof(label), "%.1f", y - DriverScenario::RobotStart().y);
    canvas.Text(x + 4, road_y + half_road + 8, label, 1, kMarking);
  }
}

// What is off screen, on the edge towards it: the road (a band, with its distance) and the other
// car (a marker).
void DrawOffScreen(const DriverStep& s, const Camera& camera, Canvas& canvas) {
  const double road_y = camera.ScreenY(0.0);
  const double half_road = 1.5 * DriverScenario::kLaneWidth * kPixelsPerUnit;
  if (road_y + half_road < 26 || road_y - half_road > canvas.height()) {
    const bool above = road_y < 26;
    const double band_y = above ? 26 : canvas.height() - 16;
    canvas.FillRect(0, band_y, canvas.width(), band_y + 16, kAsphalt);
    char label[32];
    std::snprintf(label, sizeof(label), "%s ROAD %.1f AWAY %s", above ? "^" : "V",
                  std::abs(s.robot.x) - 1.5 * DriverScenario::kLaneWidth, above ? "^" : "V");
    canvas.Text(canvas.width() / 2.0 - Canvas::TextWidth(label, 1) / 2.0, band_y + 4, label, 1,
                kMarking);
  }
  DrawCar(canvas, s.other, camera, kOther);
  DrawCar(canvas, s.robot, camera, kRobot);
  const double ox = camera.ScreenX(s.other.y), oy = camera.ScreenY(s.other.x);
  if (ox < 0 || ox > canvas.width() || oy < 26 || oy > canvas.height()) {
    const double mx = std::clamp(ox, 12.0, canvas.width() - 12.0);
    const double my = std::clamp(oy, 38.0, canvas.height() - 12.0);
    canvas.FillCircle(mx, my, 8, kOutline);
    canvas.FillCircle(mx, my, 6, kOther);
    canvas.Text(std::clamp(mx - 9.0, 2.0, canvas.width() - 20.0), my + (my > 180 ? -20 : 12), "CAR",
                1, kOther);
  }
}

}  // namespace

void DrawDriverFrame(const std::vector<DriverStep>& rollout, int frame, Canvas& canvas) {
  const DriverStep s = StateAt(rollout, static_cast<double>(frame) / VideoWriter::kFps);
  const Camera camera = CameraFor(s.robot);
  canvas.Fill(kGrass);
  DrawRoad(camera, canvas);
  DrawOffScreen(s, camera, canvas);  // with the cars, drawn over the road band, under the marker
  char status[48];
  std::snprintf(status, sizeof(status), "SPEED %.2f", s.robot.v);
  canvas.FillRect(0, 0, canvas.width(), 26, Color{30, 30, 36});
  // Right of the page's A / B badge (renderers.h).
  canvas.Text(kBadgeCornerWidth, 6, "ROBOT", 2, kRobot);
  canvas.Text(kBadgeCornerWidth + 72, 6, status, 2, kText);
  if (std::abs(s.robot.x) > 1.5 * DriverScenario::kLaneWidth)
    canvas.Text(kBadgeCornerWidth + 210, 6, "OFF ROAD", 2, Color{255, 90, 90});
  std::snprintf(status, sizeof(status), "T %.1f S", static_cast<double>(frame) / VideoWriter::kFps);
  canvas.Text(canvas.width() - Canvas::TextWidth(status, 2) - 10, 6, status, 2, kText);
}

base::Status RenderDriverVideo(const std::vector<DriverStep>& rollout, const std::string& mp4_path,
                               const std::string& poster_path) {
  auto writer = VideoWriter::Open(mp4_path, poster_path, kVideoWidth, kVideoHeight);
  if (!writer.ok()) return writer.status();
  Canvas canvas(kVideoWidth, kVideoHeight);
  for (int f = 0; f < DriverFrameCount(); ++f) {
    DrawDriverFrame(rollout, f, canvas);
    if (auto s = (*writer)->AddFrame(canvas); !s.ok()) return s;
  }
  return (*writer)->Close();
}

namespace {

constexpr Color kRoom{236, 232, 222};
constexpr Color kTable{190, 160, 120};
constexpr Color kPan{60, 60, 66};
constexpr Color kDark{40, 40, 45};
constexpr Color kHit{220, 30, 30};

Color DrinkColor(Drink d) {
  switch (d) {
    case Drink::kOrangeJuice:
      return {250, 150, 20};
    case Drink::kWater:
      return {90, 170, 240};
    case Drink::kMilk:
      return {255, 255, 255};
  }
  return {};
}

const char* DrinkLabel(Drink d) {
  switch (d) {
    case Drink::kOrangeJuice:
      return "OJ";
    case Drink::kWater:
      return "W";
    case Drink::kMilk:
      return "M";
  }
  return "";
}

// Panels: top view x in [0, 320), side view x in [320, 640). Table u in [-0.1, 1.1].
double PanelX(int panel, double u) { return panel * 320 + 20 + (u + 0.1) / 1.2 * 280; }
double TopY(double z) { return 200 - z * 280 / 1.2; }   // behind the pan (z > 0) is up
double SideY(double h) { return 300 - h * 280 / 1.2; }  // the table top at h = 0

void DrawDrink(Canvas& canvas, double x, double y, Drink drink, bool hit) {
  const Color color = DrinkColor(drink);
  if (hit) canvas.StrokeCircle(x, y, 13, 4, kHit);
  canvas.FillCircle(x, y, 9, kDark);
  canvas.FillCircle(x, y, 7.5, color);
  const char* label = DrinkLabel(drink);
  canvas.Text(x - Canvas::TextWidth(label, 1) / 2.0 + 0.5, y - 3.5, label, 1, kDark);
}

}  // namespace

int FetchFrameCount(const FetchTrajectory& t) {
  return static_cast<int>(std::lround((6.0 - 3.0 * t.speed) * VideoWriter::kFps));
}

void DrawFetchFrame(const FetchTrajectory& t, int frame, Canvas& canvas) {
  const int frames = FetchFrameCount(t);
  const double s = std::clamp(static_cast<double>(frame) / (frames - 1), 0.0, 1.0);
  canvas.Fill(kRoom);
  canvas.Line(320, 0, 320, canvas.height(), 2, kDark);
  canvas.Text(kBadgeCornerWidth, 10, "TOP VIEW", 2, kDark);  // right of the page's badge
  canvas.Text(340, 10, "SIDE VIEW", 2, kDark);

  // Top view: table, robot, customer, pan with handle, path.
  canvas.FillRect(PanelX(0, -0.05), TopY(0.45), PanelX(0, 1.05), TopY(-0.35), kTable);
  canvas.FillRect(PanelX(0, -0.1), TopY(0.1), PanelX(0, 0.0), TopY(-0.1), kDark);
  canvas.Text(PanelX(0, -0.1), TopY(-0.12) + 4, "ROBOT", 1, kDark);
  canvas.FillCircle(PanelX(0, 1.07), TopY(0.0), 14, Color{120, 90, 160});
  canvas.Text(PanelX(0, 1.07) - 30, TopY(-0.12) + 4, "CUSTOMER", 1, kDark);
  const double pan_radius_px = 0.12 * 280 / 1.2;
  canvas.FillCircle(PanelX(0, 0.5), TopY(0.0), pan_radius_px, kPan);
  if (t.pan_orientation == 0) {
    canvas.Line(PanelX(0, 0.38), TopY(0), PanelX(0, 0.22), TopY(0), 6, kPan);
  } else {
    canvas.Line(PanelX(0, 0.5), TopY(0.12), PanelX(0, 0.5), TopY(0.28), 6, kPan);
  }
  // Side view: table top, robot, customer, pan and handle.
  canvas.FillRect(PanelX(1, -0.05), SideY(0), PanelX(1, 1.05), SideY(0) + 10, kTable);
  canvas.FillRect(PanelX(1, -0.1), SideY(0.35), PanelX(1, 0.0), SideY(0), kDark);
  canvas.FillRect(PanelX(1, 1.03), SideY(0.3), PanelX(1, 1.11), SideY(0), Color{120, 90, 160});
  canvas.FillCircle(PanelX(1, 1.07), SideY(0.36), 9, Color{120, 90, 160});
  canvas.FillRect(PanelX(1, 0.38), SideY(0.12), PanelX(1, 0.62), SideY(0), kPan);
  if (t.pan_orientation == 0) {
    canvas.Line(PanelX(1, 0.38), SideY(0.12), PanelX(1, 0.22), SideY(0.20), 5, kPan);
  } else {
    // Pointing to the back: seen end-on from the side, a short stub above the rim.
    canvas.Line(PanelX(1, 0.5), SideY(0.12), PanelX(1, 0.5), SideY(0.20), 5, kPan);
  }
  // The path so far, dotted, in both views.
  for (int i = 0; i <= 120; i += 3) {
    const FetchPoint p = FetchPathPoint(t, s * i / 120.0);
    canvas.FillCircle(PanelX(0, p.u), TopY(p.z), 1.6, kDark);
    canvas.FillCircle(PanelX(1, p.u), SideY(p.h), 1.6, kDark);
  }
  const std::optional<double> contact = FirstContact(t);
  const bool touched = contact && s >= *contact;
  const FetchPoint now = FetchPathPoint(t, s);
  DrawDrink(canvas, PanelX(0, now.u), TopY(now.z), t.drink, touched);
  DrawDrink(canvas, PanelX(1, now.u), SideY(now.h), t.drink, touched);
  canvas.FillRect(0, canvas.height() - 26, canvas.width(), canvas.height(), Color{30, 30, 36});
  std::string caption = ToString(t.drink);
  caption += t.route == FetchRoute::kOver ? "  OVER THE PAN" : "  BEHIND THE PAN";
  canvas.Text(10, canvas.height() - 20, caption, 2, kText);
  if (touched)  // left of the page's Replay button, shown over the last frame (renderers.h)
    canvas.Text(canvas.width() - kReplayCornerWidth - Canvas::TextWidth("HIT!", 2) - 10,
                canvas.height() - 20, "HIT!", 2, kHit);
}

base::Status RenderFetchVideo(const FetchTrajectory& t, const std::string& mp4_path,
                              const std::string& poster_path) {
  auto writer = VideoWriter::Open(mp4_path, poster_path, kVideoWidth, kVideoHeight);
  if (!writer.ok()) return writer.status();
  Canvas canvas(kVideoWidth, kVideoHeight);
  for (int f = 0; f < FetchFrameCount(t); ++f) {
    DrawFetchFrame(t, f, canvas);
    if (auto s = (*writer)->AddFrame(canvas); !s.ok()) return s;
  }
  return (*writer)->Close();
}

}  // namespace scalestudy::environments
