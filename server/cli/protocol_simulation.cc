#include "cli/protocol_simulation.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>

#include "analysis/study_analysis.h"
#include "analysis/study_measures.h"
#include "bot/study_bot.h"
#include "http/study_server.h"
#include "learner/rng.h"
#include "store/database.h"
#include "store/study_results.h"
#include "study/engine.h"
#include "study/steps/step_type.h"
#include "study/study_learner.h"

namespace scalestudy {
namespace {

AcrossReplications Across(const std::vector<double>& values) {
  AcrossReplications out;
  if (values.empty()) return {NAN, NAN};
  for (double v : values) out.mean += v;
  out.mean /= static_cast<double>(values.size());
  if (values.size() < 2) return out;
  double squares = 0.0;
  for (double v : values) squares += (v - out.mean) * (v - out.mean);
  out.sd = std::sqrt(squares / static_cast<double>(values.size() - 1));
  return out;
}

// Guards the making of replication folders against RemoveProtocolSimulationScratch.
struct Scratch {
  std::mutex mutex;
  bool removed = false;  // RemoveProtocolSimulationScratch was called: make no more
};
Scratch& TheScratch() {
  static Scratch scratch;
  return scratch;
}

// The folders that may hold the throwaway databases: $TMPDIR if set, else memory-backed
// /dev/shm, else the system's temporary folder.
std::vector<std::filesystem::path> ScratchRoots() {
  if (const char* tmpdir = std::getenv("TMPDIR"); tmpdir && *tmpdir) return {tmpdir};
  std::error_code error;
  std::vector<std::filesystem::path> roots = {"/dev/shm"};
  if (const auto system = std::filesystem::temp_directory_path(error); !error)
    roots.push_back(system);
  return roots;
}

// This process's folder in `root`; each replication has its own folder inside.
std::filesystem::path ProcessFolder(const std::filesystem::path& root) {
  return root / ("scalestudy_simulate_" + std::to_string(::getpid()));
}

// Where a replication's database goes: /dev/shm when it is writable and has `bytes` free (unless
// TMPDIR is set), else the system's temporary folder. The engine syncs every commit to the disk
// (synchronous = FULL); on a disk that took a third of a replication's time (2.0 s vs 1.4 s for
// fetch_experiment1 with 18 participants), and the simulation needs no durability.
std::filesystem::path ScratchFolder(std::uintmax_t bytes) {
  const std::vector<std::filesystem::path> roots = ScratchRoots();
  std::error_code error;
  const std::filesystem::path& first = roots.front();
  if (roots.size() > 1 && std::filesystem::is_directory(first, error) &&
      ::access(first.c_str(), W_OK) == 0) {
    const std::filesystem::space_info space = std::filesystem::space(first, error);
    if (!error && space.available >= bytes) return ProcessFolder(first);
  }
  return ProcessFolder(roots.back());
}
// A replication's database grows by about 0.3 MB per participant (measured: 10.8 MB for 36 in
// fetch_experiment1); room for three times that in every database open at once.
constexpr std::uintmax_t kScratchBytesPerParticipant = 1u << 20;

// The protocol as the simulation serves it: bots need no minimum answer time (they would wait
// min_answer_ms at every query), everything else unchanged.
study::Protocol Simulated(study::Protocol protocol) {
  protocol.min_answer_ms = 0;
  for (study::Block& block : protocol.blocks) block.feedback.min_exposure_ms = 0;
  return protocol;
}

// A simulated study's analysis and its attention checks' outcomes.
struct Replication {
  analysis::StudyAnalysis analysis;
  std::vector<store::ParticipantResults> participants;
};

// Makes the replication's empty scratch folder `dir`; none once RemoveProtocolSimulationScratch
// has begun.
base::Status MakeScratchFolder(const std::filesystem::path& dir) {
  std::lock_guard lock(TheScratch().mutex);
  if (TheScratch().removed) return base::Status::Error("stopped");
  std::error_code error;
  std::filesystem::remove_all(dir, error);
  if (std::filesystem::create_directories(dir, error); error)
    return base::Status::Error("cannot make a scratch folder " + dir.string() + ": " +
                               error.message() + " (set TMPDIR to a writable folder)");
  return base::Status::Ok();
}

// The study served on the database `db_path` (no videos) and played by `n` bots seeded by
// `seed`; an error unless every one completes.
base::Status ServeAndPlay(const study::Protocol& protocol, const learner::TrajectorySet& set,
                          const ProtocolSimulationSpec& spec, int n, std::uint64_t seed,
                          const std::filesystem::path& dir, const std::string& db_path) {
  study::EngineOptions engine_options;
  engine_options.database = db_path;
  engine_options.secret_key = "scalestudy-simulate-" + std::to_string(seed);
  engine_options.learning_slots = 1;
  engine_options.seed = seed & study::kMaxStudySeed;
  auto engine = study::StudyEngine::Create(protocol, set, engine_options);
  if (!engine.ok()) return engine.status();
  http::ServerOptions server_options;
  server_options.web_dir = dir.string();
  server_options.videos_dir = dir.string();
  server_options.io_threads = 1;
  server_options.threads = 2;
  server_options.registrations_per_minute = 0;
  http::StudyServer server(**engine, server_options);
  auto port = server.Bind("127.0.0.1", 0);
  if (!port.ok()) return port.status();
  std::thread serving([&server] { server.Run(); });
  bot::BotOptions bots;
  bots.url = "http://127.0.0.1:" + std::to_string(*port);
  bots.study = protocol.study_id;
  bots.participants = n;
  // One participant at a time: registration order, hence each simulated user's counterbalancing
  // slot and seed, is then fixed by the seed (replications run in parallel instead).
  bots.concurrency = 1;
  bots.seed = seed;
  bots.sigma = spec.true_sigma;
  bots.alphas = spec.alphas;
  const bot::BotReport report = bot::RunBots(bots, set);
  server.Stop();
  serving.join();
  if (report.completed != n)
    return base::Status::Error(
        std::to_string(n - report.completed) + " of " + std::to_string(n) +
        " simulated participants failed" +
        (report.errors.empty() ? "" : " (" + report.errors.begin()->first + ")"));
  return base::Status::Ok();
}

// One simulated study of `n` participants: served on a temporary database, played by bots,
// analysed.
base::StatusOr<Replication> RunOnce(const study::Protocol& protocol,
                                    const learner::TrajectorySet& set,
                                    const study::StudyLearner& learner,
                                    const ProtocolSimulationSpec& spec, int n, int replication,
                                    const std::string& call) {
  const std::uint64_t seed = learner::DeriveSeed(
      spec.seed, {static_cast<std::uint64_t>(n), static_cast<std::uint64_t>(replication)});
  const std::filesystem::path dir =
      ScratchFolder(kScratchBytesPerParticipant * static_cast<std::uintmax_t>(n) *
                    static_cast<std::uintmax_t>(spec.threads)) /
      call / (std::to_string(n) + "_" + std::to_string(replication));
  if (base::Status s = MakeScratchFolder(dir); !s.ok()) return s;
  struct Cleanup {
    std::filesystem::path dir;
    ~Cleanup() {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  } cleanup{dir};
  const std::string db_path = (dir / "study.sqlite3").string();
  if (base::Status s = ServeAndPlay(protocol, set, spec, n, seed, dir, db_path); !s.ok()) return s;
  auto db = store::Database::Open(db_path);
  if (!db.ok()) return db.status();
  auto measures = analysis::MeasureStudy(**db, protocol, learner,
                                         analysis::PosteriorSource::kStoredOrReplay, false);
  if (!measures.ok()) return measures.status();
  auto participants =
      store::LoadParticipantResults(**db, protocol.study_id, study::StoredStepKinds());
  if (!participants.ok()) return participants.status();
  return Replication{analysis::Analyze(protocol, std::move(measures).value()),
                     std::move(participants).value()};
}

// Every attention check of the protocol, none answered yet.
std::vector<PredictedAttentionCheck> AttentionChecksOf(const study::Protocol& protocol) {
  std::vector<PredictedAttentionCheck> checks;
  for (const study::Block& block : protocol.blocks)
    for (size_t c = 0; c < block.attention_checks.size(); ++c)
      checks.push_back({block.id, static_cast<int>(c),
                        std::string(study::ToString(block.attention_checks[c].expect)),
                        block.attention_checks[c].tolerance, 0, 0});
  return checks;
}

// Counts `participants`' answered checks into `checks` (AttentionChecksOf's list).
void CountAttentionChecks(const study::Protocol& protocol,
                          const std::vector<store::ParticipantResults>& participants,
                          std::vector<PredictedAttentionCheck>& checks) {
  for (const store::ParticipantResults& p : participants) {
    for (const store::AttentionCheckResult& answered : p.attention_checks) {
      if (answered.block_position >= static_cast<int>(p.block_order.size())) continue;
      const study::Block& block =
          protocol.blocks[static_cast<size_t>(p.block_order[answered.block_position])];
      for (PredictedAttentionCheck& check : checks) {
        if (check.block_id != block.id || check.check_index != answered.check_index) continue;
        ++check.answered;
        check.passed += answered.passed ? 1 : 0;
      }
    }
  }
}

// One replication's planned comparisons counted into `planned` (made on the first call), their
// Hedges' g into `g`.
void CountPlanned(const std::vector<analysis::PlannedResult>& results,
                  std::vector<PredictedPlanned>& planned, std::vector<std::vector<double>>& g) {
  if (planned.empty()) {
    for (const auto& r : results) planned.push_back({r.plan.id, r.plan.hypothesis, 0, {}, {}});
    g.resize(results.size());
  }
  for (size_t i = 0; i < results.size() && i < planned.size(); ++i) {
    planned[i].supported += results[i].significant ? 1 : 0;
    if (results[i].comparison && std::isfinite(results[i].comparison->effect.g))
      g[i].push_back(results[i].comparison->effect.g);
  }
}

// The replications at size n on spec.threads workers, each its own server and database, in
// replication order (so the result does not depend on the scheduling); `one_done` after each.
std::vector<base::StatusOr<Replication>> RunReplications(const study::Protocol& protocol,
                                                         const learner::TrajectorySet& set,
                                                         const study::StudyLearner& learner,
                                                         const ProtocolSimulationSpec& spec, int n,
                                                         const std::string& call,
                                                         const std::function<void()>& one_done) {
  std::vector<std::optional<base::StatusOr<Replication>>> runs(
      static_cast<size_t>(spec.replications));
  std::atomic<int> next{0};
  std::mutex progress_mutex;
  auto worker = [&] {
    for (int r = next++; r < spec.replications; r = next++) {
      runs[static_cast<size_t>(r)] = RunOnce(protocol, set, learner, spec, n, r, call);
      std::lock_guard lock(progress_mutex);
      if (one_done) one_done();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(spec.threads, spec.replications); ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& thread : pool) thread.join();
  std::vector<base::StatusOr<Replication>> out;
  for (auto& run : runs) out.push_back(std::move(*run));
  return out;
}

// The replications' results gathered, to be summarised at the size.
struct SizeTally {
  std::map<std::string, std::vector<double>> ll_mean, ll_sd, rating;  // by block id
  std::vector<PredictedTest> tests;
  std::vector<std::vector<double>> g_values;   // tests[t]'s Hedges' g over the replications
  std::vector<std::vector<double>> planned_g;  // the same of the planned comparisons

  // One replication's conditions and tests; `out`'s conditions and planned comparisons too.
  void Add(const analysis::StudyAnalysis& analysed, PredictionAtSize& out) {
    for (const analysis::ConditionSummary& c : analysed.conditions) {
      if (out.conditions.size() < analysed.conditions.size())
        out.conditions.push_back({c.condition.block_id, c.condition.label, {}, {}, {}});
      if (c.log_likelihood.n > 0) ll_mean[c.condition.block_id].push_back(c.log_likelihood.mean);
      if (c.log_likelihood.n > 1)
        ll_sd[c.condition.block_id].push_back(c.log_likelihood.standard_error *
                                              std::sqrt(c.log_likelihood.n));
      if (c.rating.n > 0) rating[c.condition.block_id].push_back(c.rating.mean);
    }
    for (const analysis::Comparison& c : analysed.comparisons) {
      const PredictedTest test{c.measure, c.a, c.b, c.design, {}, 0.0, 0.0, 1.0, {}};
      auto found = std::find_if(tests.begin(), tests.end(),
                                [&](const PredictedTest& t) { return SameTest(t, test); });
      if (found == tests.end()) {
        tests.push_back(test);
        g_values.emplace_back();
        found = tests.end() - 1;
      }
      found->p_values.push_back(c.test.p_value);
      if (std::isfinite(c.effect.g))
        g_values[static_cast<size_t>(found - tests.begin())].push_back(c.effect.g);
    }
    CountPlanned(analysed.planned, out.planned, planned_g);
  }

  // The summaries over R replications into `out`: means across them, and each test's power
  // (the share significant at 0.05; a replication that could not run the test counts as not
  // significant) with its Clopper-Pearson interval.
  void Summarise(int replications, PredictionAtSize& out) {
    for (PredictedCondition& c : out.conditions) {
      c.log_likelihood_mean = Across(ll_mean[c.block_id]);
      c.log_likelihood_sd = Across(ll_sd[c.block_id]);
      c.rating_mean = Across(rating[c.block_id]);
    }
    for (size_t i = 0; i < tests.size(); ++i) {
      PredictedTest& t = tests[i];
      const auto significant =
          std::count_if(t.p_values.begin(), t.p_values.end(), [](double p) { return p < 0.05; });
      t.power = static_cast<double>(significant) / replications;
      const analysis::Proportion interval =
          analysis::ClopperPearson(static_cast<int>(significant), replications);
      t.power_low = interval.low;
      t.power_high = interval.high;
      t.hedges_g = Across(g_values[i]);
    }
    for (size_t i = 0; i < out.planned.size(); ++i) {
      out.planned[i].power = analysis::ClopperPearson(out.planned[i].supported, replications);
      out.planned[i].hedges_g = Across(planned_g[i]);
    }
    out.tests = std::move(tests);
  }
};

// R replications at size n, summarised.
base::StatusOr<PredictionAtSize> RunSize(const study::Protocol& protocol,
                                         const learner::TrajectorySet& set,
                                         const study::StudyLearner& learner,
                                         const ProtocolSimulationSpec& spec, int n,
                                         const std::string& call,
                                         const std::function<void()>& one_done) {
  PredictionAtSize out;
  out.participants = n;
  out.replications = spec.replications;
  const auto start = std::chrono::steady_clock::now();
  const auto runs = RunReplications(protocol, set, learner, spec, n, call, one_done);
  out.attention_checks = AttentionChecksOf(protocol);
  SizeTally tally;
  for (const auto& run : runs) {
    if (!run.ok()) return run.status();
    CountAttentionChecks(protocol, run->participants, out.attention_checks);
    tally.Add(run->analysis, out);
  }
  out.seconds_per_replication =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
      spec.replications;
  tally.Summarise(spec.replications, out);
  return out;
}

}  // namespace

base::Status ProtocolSimulationSpec::Validate() const {
  auto invalid = [](const char* field, const std::string& what) {
    return base::Status::InvalidArgument(field, std::string("--") + field + ": " + what);
  };
  if (participants < 2) return invalid("participants", "must be at least 2 (for a t-test)");
  if (replications < 1) return invalid("replications", "must be at least 1");
  if (threads < 1) return invalid("threads", "must be at least 1");
  if (!(true_sigma > 0.0)) return invalid("true-sigma", "must be positive");
  if (alphas.empty()) return invalid("alphas", "no alpha given");
  for (double a : alphas)
    if (!(a > 0.0 && a <= 1.0)) return invalid("alphas", "must be in (0, 1]");
  for (int n : search_sizes)
    if (n < 2) return invalid("search-n", "every size must be at least 2");
  return base::Status::Ok();
}

bool SameTest(const PredictedTest& x, const PredictedTest& y) {
  return x.measure == y.measure && x.a == y.a && x.b == y.b;
}

const PredictedTest* FindTest(const PredictionAtSize& at, const PredictedTest& test) {
  for (const PredictedTest& t : at.tests)
    if (SameTest(t, test)) return &t;
  return nullptr;
}

void RemoveProtocolSimulationScratch() {
  std::lock_guard lock(TheScratch().mutex);
  TheScratch().removed = true;
  // No new replication folder appears now, but a replication under way may still add a file to
  // its own (SQLite's -wal or -shm) while it is being removed: try again until all are gone.
  for (int attempt = 0; attempt < 100; ++attempt) {
    bool left = false;
    for (const std::filesystem::path& root : ScratchRoots()) {
      std::error_code error;
      std::filesystem::remove_all(ProcessFolder(root), error);
      left |= std::filesystem::exists(ProcessFolder(root), error);
    }
    if (!left) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

std::vector<std::optional<int>> SmallestSizesWithPower(const std::vector<PredictionAtSize>& sizes,
                                                       double power) {
  std::vector<std::optional<int>> out;
  if (sizes.empty()) return out;
  for (const PredictedTest& planned : sizes.front().tests) {
    std::optional<int> smallest;
    for (const PredictionAtSize& at : sizes)
      if (const PredictedTest* t = FindTest(at, planned);
          t && t->power >= power && (!smallest || at.participants < *smallest))
        smallest = at.participants;
    out.push_back(smallest);
  }
  return out;
}

base::StatusOr<ProtocolSimulationResult> SimulateProtocol(
    const study::Protocol& protocol, const learner::TrajectorySet& set,
    const ProtocolSimulationSpec& spec, const std::function<void(int, int)>& progress) {
  if (base::Status s = spec.Validate(); !s.ok()) return s;
  const study::Protocol served = Simulated(protocol);
  auto learner = study::StudyLearner::Create(served, set);
  if (!learner.ok()) return learner.status();
  std::vector<int> sizes = {spec.participants};
  std::vector<int> search = spec.search_sizes;
  std::sort(search.begin(), search.end());
  for (int n : search)
    if (n != spec.participants) sizes.push_back(n);
  // This call's replications keep their folders in <scratch>/scalestudy_simulate_<pid>/<call>,
  // removed with it whatever happens (a signal: RemoveProtocolSimulationScratch).
  static std::atomic<int> calls{0};
  const std::string call = std::to_string(calls++);
  struct RemoveCallFolders {
    const std::string& call;
    ~RemoveCallFolders() {
      for (const std::filesystem::path& root : ScratchRoots()) {
        std::error_code ignored;
        std::filesystem::remove_all(ProcessFolder(root) / call, ignored);
        std::filesystem::remove(ProcessFolder(root), ignored);  // once empty
      }
    }
  } remove_call_folders{call};
  const int total = static_cast<int>(sizes.size()) * spec.replications;
  int done = 0;
  ProtocolSimulationResult result;
  for (int n : sizes) {
    auto at = RunSize(served, set, **learner, spec, n, call, [&] {
      if (progress) progress(++done, total);
    });
    if (!at.ok()) return at.status();
    result.sizes.push_back(std::move(at).value());
  }
  result.smallest_n_for_80_percent_power = SmallestSizesWithPower(result.sizes, 0.8);
  return result;
}

}  // namespace scalestudy
