// Video frames of the two environments, drawn by the project's own code.
#ifndef ENVIRONMENTS_RENDERERS_H_
#define ENVIRONMENTS_RENDERERS_H_

#include <string>
#include <vector>

#include "base/status.h"
#include "environments/canvas.h"
#include "environments/driver.h"
#include "environments/fetch.h"

namespace scalestudy::environments {

inline constexpr int kVideoWidth = 640;
inline constexpr int kVideoHeight = 360;

// The participant's page lays its A / B badge over a video's top-left corner and, once the video
// has ended, its Replay button over the bottom-right corner (web/assets/style.css). In frame
// pixels, at a phone's width where they cover the most (a 310 px wide video), the frames keep
// their text out of these corners.
inline constexpr int kBadgeCornerWidth = 120, kBadgeCornerHeight = 104;
inline constexpr int kReplayCornerWidth = 220, kReplayCornerHeight = 60;

// Driver: a top-down road running left to right (the left lane at the top), the robot car in
// orange, the other car in white; the camera follows the robot, with distance marks on the
// road. 5 s (the 50-step horizon) at 30 frames per second, states interpolated between steps.
int DriverFrameCount();
void DrawDriverFrame(const std::vector<DriverStep>& rollout, int frame, Canvas& canvas);

// Fetch: a top view (left: behind or over the pan, the handle's direction) and a side view
// (right: the path's height), the drink as a labelled glass in its colour, a red mark and "HIT"
// once it touches the pan. Duration 6 - 3 * speed seconds (3 to 6 s).
int FetchFrameCount(const FetchTrajectory& t);
void DrawFetchFrame(const FetchTrajectory& t, int frame, Canvas& canvas);

// Renders every frame to mp4_path and the first frame to poster_path.
base::Status RenderDriverVideo(const std::vector<DriverStep>& rollout, const std::string& mp4_path,
                               const std::string& poster_path);
base::Status RenderFetchVideo(const FetchTrajectory& t, const std::string& mp4_path,
                              const std::string& poster_path);

}  // namespace scalestudy::environments

#endif  // ENVIRONMENTS_RENDERERS_H_
