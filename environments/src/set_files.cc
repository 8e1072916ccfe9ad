#include "environments/set_files.h"

#include <filesystem>
#include <fstream>

namespace environments {
namespace {

learner::Status Prepare(const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) return learner::Status::Error(dir + ": cannot create the folder: " + error.message());
  return learner::Status::Ok();
}

learner::Status Check(const std::ofstream& out, const std::string& path) {
  return out ? learner::Status::Ok() : learner::Status::Error(path + ": cannot write the file");
}

}  // namespace

learner::Status WriteFeaturesCsv(const learner::TrajectorySet& set, const std::string& path) {
  std::ofstream out(path);
  out.precision(17);
  out << "id";
  for (const auto& name : set.feature_names()) out << ',' << name;
  out << '\n';
  for (int i = 0; i < set.size(); ++i) {
    out << set.ids()[i];
    for (int j = 0; j < set.dimension(); ++j) out << ',' << set.features()(i, j);
    out << '\n';
  }
  return Check(out, path);
}

learner::Status WriteDriverSet(const DriverSet& set, const std::string& dir) {
  if (auto s = Prepare(dir); !s.ok()) return s;
  if (auto s = WriteFeaturesCsv(set.features, dir + "/features.csv"); !s.ok()) return s;
  const auto& ids = set.features.ids();
  {
    const std::string path = dir + "/controls.csv";
    std::ofstream out(path);
    out.precision(17);
    out << "id";
    for (int k = 0; k < DriverScenario::kSegments; ++k)
      out << ",steer_" << k << ",acceleration_" << k;
    out << '\n';
    for (int i = 0; i < set.controls.rows(); ++i) {
      out << ids[i];
      for (int j = 0; j < set.controls.cols(); ++j) out << ',' << set.controls(i, j);
      out << '\n';
    }
    if (auto s = Check(out, path); !s.ok()) return s;
  }
  {
    const std::string path = dir + "/weights.csv";
    std::ofstream out(path);
    out.precision(17);
    out << "id";
    for (const auto& name : set.features.feature_names()) out << ",w_" << name;
    out << '\n';
    for (int i = 0; i < set.weights.rows(); ++i) {
      out << ids[i];
      for (int j = 0; j < set.weights.cols(); ++j) out << ',' << set.weights(i, j);
      out << '\n';
    }
    if (auto s = Check(out, path); !s.ok()) return s;
  }
  {
    const std::string path = dir + "/states.csv";
    std::ofstream out(path);
    out.precision(9);
    out << "id,step,robot_x,robot_y,robot_theta,robot_v,other_x,other_y,other_theta,other_v\n";
    for (size_t i = 0; i < set.rollouts.size(); ++i) {
      for (size_t t = 0; t < set.rollouts[i].size(); ++t) {
        const DriverStep& s = set.rollouts[i][t];
        out << ids[i] << ',' << t << ',' << s.robot.x << ',' << s.robot.y << ',' << s.robot.theta
            << ',' << s.robot.v << ',' << s.other.x << ',' << s.other.y << ',' << s.other.theta
            << ',' << s.other.v << '\n';
      }
    }
    if (auto s = Check(out, path); !s.ok()) return s;
  }
  std::ofstream info(dir + "/environment.txt");
  info << "driver\n";
  return Check(info, dir + "/environment.txt");
}

learner::Status WriteFetchSet(const FetchSet& set, const std::string& dir) {
  if (auto s = Prepare(dir); !s.ok()) return s;
  if (auto s = WriteFeaturesCsv(set.features, dir + "/features.csv"); !s.ok()) return s;
  const std::string path = dir + "/factors.csv";
  std::ofstream out(path);
  out << "id,drink,pan_orientation,route,max_height,speed\n";
  for (size_t i = 0; i < set.trajectories.size(); ++i) {
    const FetchTrajectory& t = set.trajectories[i];
    out << set.features.ids()[i] << ',' << ToString(t.drink) << ',' << t.pan_orientation << ','
        << (t.route == FetchRoute::kOver ? "over" : "behind") << ',' << t.max_height << ','
        << t.speed << '\n';
  }
  if (auto s = Check(out, path); !s.ok()) return s;
  std::ofstream info(dir + "/environment.txt");
  info << "fetch\n";
  return Check(info, dir + "/environment.txt");
}

}  // namespace environments
