#include "environments/set_files.h"

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace scalestudy::environments {
namespace {

base::Status Prepare(const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) return base::Status::Error(dir + ": cannot create the folder: " + error.message());
  return base::Status::Ok();
}

base::Status Check(const std::ofstream& out, const std::string& path) {
  return out ? base::Status::Ok() : base::Status::Error(path + ": cannot write the file");
}

// Reads a CSV with a header into rows of fields; calls row(fields, line) for each data row.
base::Status ReadCsv(const std::string& path, size_t columns,
                     const std::function<base::Status(const std::vector<std::string>&, int)>& row) {
  std::ifstream in(path);
  if (!in) return base::Status::Error(path + ": cannot open the file");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1 || line.empty()) continue;
    std::vector<std::string> fields;
    std::stringstream fields_in(line);
    std::string field;
    while (std::getline(fields_in, field, ',')) fields.push_back(field);
    if (fields.size() != columns) {
      return base::Status::Error(path + ":" + std::to_string(number) + ": expected " +
                                 std::to_string(columns) + " columns, found " +
                                 std::to_string(fields.size()));
    }
    if (auto s = row(fields, number); !s.ok())
      return base::Status::Error(path + ":" + std::to_string(number) + ": " + s.message());
  }
  return base::Status::Ok();
}

// id + one column per name; row i is ids[i] followed by values.row(i).
base::Status WriteMatrixCsv(const std::string& path, const std::vector<std::string>& names,
                            const std::vector<std::string>& ids, const learner::Matrix& values) {
  std::ofstream out(path);
  out.precision(17);
  out << "id";
  for (const auto& name : names) out << ',' << name;
  out << '\n';
  for (Eigen::Index i = 0; i < values.rows(); ++i) {
    out << ids[i];
    for (Eigen::Index j = 0; j < values.cols(); ++j) out << ',' << values(i, j);
    out << '\n';
  }
  return Check(out, path);
}

base::StatusOr<double> Number(const std::string& text) {
  try {
    size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size()) return value;
  } catch (const std::exception&) {
  }
  return base::Status::Error("'" + text + "' is not a number");
}

}  // namespace

base::StatusOr<std::string> ReadEnvironmentName(const std::string& dir) {
  std::ifstream in(dir + "/environment.txt");
  std::string name;
  if (!(in >> name) || (name != "driver" && name != "fetch")) {
    return base::Status::Error(dir +
                               "/environment.txt: missing or not 'driver' or 'fetch'; "
                               "make the set with 'scalestudy envs generate'");
  }
  return name;
}

base::StatusOr<DriverRollouts> ReadDriverRollouts(const std::string& dir) {
  DriverRollouts result;
  auto status = ReadCsv(dir + "/states.csv", 10, [&](const std::vector<std::string>& f, int) {
    double v[8];
    for (int i = 0; i < 8; ++i) {
      auto n = Number(f[2 + i]);
      if (!n.ok()) return n.status();
      v[i] = *n;
    }
    if (result.ids.empty() || result.ids.back() != f[0]) {
      result.ids.push_back(f[0]);
      result.rollouts.emplace_back();
    }
    result.rollouts.back().push_back({{v[0], v[1], v[2], v[3]}, {v[4], v[5], v[6], v[7]}});
    return base::Status::Ok();
  });
  if (!status.ok()) return status;
  for (size_t i = 0; i < result.rollouts.size(); ++i) {
    if (result.rollouts[i].size() != static_cast<size_t>(DriverScenario::kSteps)) {
      return base::Status::Error(dir + "/states.csv: trajectory '" + result.ids[i] + "' has " +
                                 std::to_string(result.rollouts[i].size()) + " steps, expected " +
                                 std::to_string(DriverScenario::kSteps));
    }
  }
  return result;
}

base::StatusOr<FetchTrajectories> ReadFetchTrajectories(const std::string& dir) {
  FetchTrajectories result;
  auto status = ReadCsv(dir + "/factors.csv", 6, [&](const std::vector<std::string>& f, int) {
    FetchTrajectory t;
    if (f[1] == "orange juice") {
      t.drink = Drink::kOrangeJuice;
    } else if (f[1] == "water") {
      t.drink = Drink::kWater;
    } else if (f[1] == "milk") {
      t.drink = Drink::kMilk;
    } else {
      return base::Status::Error("unknown drink '" + f[1] + "'");
    }
    if (f[2] != "0" && f[2] != "1") return base::Status::Error("pan_orientation must be 0 or 1");
    t.pan_orientation = f[2] == "1";
    if (f[3] != "over" && f[3] != "behind")
      return base::Status::Error("route must be over or behind");
    t.route = f[3] == "over" ? FetchRoute::kOver : FetchRoute::kBehind;
    auto height = Number(f[4]);
    auto speed = Number(f[5]);
    if (!height.ok()) return height.status();
    if (!speed.ok()) return speed.status();
    t.max_height = *height;
    t.speed = *speed;
    result.ids.push_back(f[0]);
    result.trajectories.push_back(t);
    return base::Status::Ok();
  });
  if (!status.ok()) return status;
  return result;
}

base::Status WriteFeaturesCsv(const learner::TrajectorySet& set, const std::string& path) {
  return WriteMatrixCsv(path, set.feature_names(), set.ids(), set.features());
}

base::Status WriteDriverSet(const DriverSet& set, const std::string& dir) {
  if (auto s = Prepare(dir); !s.ok()) return s;
  if (auto s = WriteFeaturesCsv(set.features, dir + "/features.csv"); !s.ok()) return s;
  const auto& ids = set.features.ids();
  std::vector<std::string> control_names, weight_names;
  for (int k = 0; k < DriverScenario::kSegments; ++k) {
    control_names.push_back("steer_" + std::to_string(k));
    control_names.push_back("acceleration_" + std::to_string(k));
  }
  for (const auto& name : set.features.feature_names()) weight_names.push_back("w_" + name);
  if (auto s = WriteMatrixCsv(dir + "/controls.csv", control_names, ids, set.controls); !s.ok())
    return s;
  if (auto s = WriteMatrixCsv(dir + "/weights.csv", weight_names, ids, set.weights); !s.ok())
    return s;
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

base::Status WriteFetchSet(const FetchSet& set, const std::string& dir) {
  if (auto s = Prepare(dir); !s.ok()) return s;
  if (auto s = WriteFeaturesCsv(set.features, dir + "/features.csv"); !s.ok()) return s;
  const std::string path = dir + "/factors.csv";
  std::ofstream out(path);
  out.precision(17);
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

}  // namespace scalestudy::environments
