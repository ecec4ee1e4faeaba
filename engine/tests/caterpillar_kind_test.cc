// The inverse_dynamics job kind: recorded trials as JSON and CSV, and typed errors for bad input.
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <gtest/gtest.h>

#include "modeshaper/caterpillar/synthetic.h"
#include "modeshaper/io/file_refs.h"
#include "modeshaper/job.h"

namespace modeshaper {
namespace {

using caterpillar::CrawlOptions;
using caterpillar::GenerateCrawl;
using caterpillar::ManducaModel;

constexpr int kFrames = 120;

// A recorded-trial job built from a synthetic crawl, with the template the generator used.
Json RecordedJob() {
  CrawlOptions o;
  o.frames = kFrames;
  const caterpillar::Crawl c = GenerateCrawl(ManducaModel(), o, caterpillar::IdOptions{});
  Json markers = Json::array(), forces = Json::array(), legs = Json::array();
  for (int f = 0; f < kFrames; ++f) {
    Json row = Json::array(), frow = Json::array();
    for (Eigen::Index i = 0; i < c.trial.markers.cols(); ++i) row.push_back(c.trial.markers(f, i));
    for (Eigen::Index i = 0; i < c.trial.reactions.cols(); ++i) frow.push_back(c.trial.reactions(f, i));
    markers.push_back(row);
    forces.push_back(frow);
  }
  const auto model = ManducaModel();
  for (std::size_t p = 0; p < model.prolegs.size(); ++p) {
    const auto& s = c.contacts.swing[p].front();
    legs.push_back({{"name", model.prolegs[p].name}, {"swing", Json::array({Json::array({s.start, s.end})})}});
  }
  return {{"kind", "inverse_dynamics"},
          {"spec", {{"trial", {{"sample_rate", 100},
                               {"markers", {{"frames", markers}}},
                               {"ground_reactions", {{"frames", forces}}},
                               {"contacts", {{"period", 3.54}, {"prolegs", legs}}}}}}}};
}

std::string Csv(const Json& rows, const std::string& first) {
  std::ostringstream s;
  s << std::setprecision(17) << first;
  for (std::size_t c = 0; c < rows[0].size(); ++c) s << ",c" << c;
  s << "\n";
  for (std::size_t f = 0; f < rows.size(); ++f) {
    s << f;
    for (const auto& v : rows[f]) s << "," << v.get<double>();
    s << "\n";
  }
  return s.str();
}

void ExpectError(const Json& job, const std::string& path, const std::string& fragment) {
  const Json r = RunJob(job);
  EXPECT_EQ(ValidateJob(job)["error"], r["error"]) << "validate and run disagree";
  ASSERT_EQ(r["status"], "error") << r.dump();
  EXPECT_EQ(r["error"]["code"], "invalid_spec") << r.dump();
  EXPECT_EQ(r["error"]["path"], path) << r.dump();
  EXPECT_NE(r["error"]["message"].get<std::string>().find(fragment), std::string::npos) << r.dump();
}

TEST(InverseDynamicsKind, RunsARecordedTrialGivenAsJsonArrays) {
  const Json r = RunJob(RecordedJob());
  ASSERT_EQ(r["status"], "ok") << r.dump().substr(0, 500);
  const Json& res = r["result"];
  EXPECT_EQ(res["frames"], kFrames);
  EXPECT_EQ(res["model"]["unknowns"], 60);
  EXPECT_EQ(res["inverse_kinematics"]["status_counts"]["converged"], kFrames);
  for (const auto& c : res["inverse_dynamics"][0]["correlation"]) {
    if (!c["y"].is_null()) {
      EXPECT_GE(c["y"].get<double>(), 0.9) << c.dump();
    }
  }
  EXPECT_EQ(res["inverse_dynamics"][0]["internal"]["axial"]["rows"], kFrames);
}

TEST(InverseDynamicsKind, ReadsCsvTextTheSameAsJsonArrays) {
  Json job = RecordedJob();
  const Json json_result = RunJob(job)["result"]["inverse_dynamics"][0]["mean_correlation"];
  Json& t = job["spec"]["trial"];
  t["markers"] = {{"csv", Csv(t["markers"]["frames"], "frame")}};
  t["ground_reactions"] = {{"csv", Csv(t["ground_reactions"]["frames"], "frame")}};
  const Json r = RunJob(job);
  ASSERT_EQ(r["status"], "ok") << r.dump().substr(0, 500);
  EXPECT_NEAR(r["result"]["inverse_dynamics"][0]["mean_correlation"]["y"].get<double>(), json_result["y"].get<double>(), 1e-9);
}

TEST(InverseDynamicsKind, RejectsAMissingMarkerInAFrame) {
  Json job = RecordedJob();
  job["spec"]["trial"]["markers"]["frames"][7][4] = nullptr;
  ExpectError(job, "/spec/trial/markers", "frame 7: marker 3");
  Json csv = RecordedJob();
  std::string text = Csv(csv["spec"]["trial"]["markers"]["frames"], "frame");
  const auto line = text.find("\n3,");
  const auto cell = text.find(',', line + 3);
  text.replace(cell + 1, text.find(',', cell + 1) - cell - 1, "");
  csv["spec"]["trial"]["markers"] = {{"csv", text}};
  ExpectError(csv, "/spec/trial/markers", "frame 3: marker 1");
}

TEST(InverseDynamicsKind, RejectsAMarkerOnALinkThatDoesNotExist) {
  Json job = RecordedJob();
  Json markers = Json::array();
  for (int k = 0; k < 13; ++k) markers.push_back({{"link", k == 0 ? 1 : k}, {"axial_fraction", k == 0 ? 1.0 : 0.0}});
  markers[5]["link"] = 13;
  job["spec"]["model"] = {{"markers", markers}};
  ExpectError(job, "/spec/model/markers/5/link", "no such link");
}

TEST(InverseDynamicsKind, RejectsAContactScheduleThatLeavesTheBodyAirborne) {
  Json job = RecordedJob();
  for (auto& leg : job["spec"]["trial"]["contacts"]["prolegs"]) leg["swing"] = Json::array({Json::array({0.1, 0.3})});
  ExpectError(job, "/spec/trial/contacts", "airborne");
}

TEST(InverseDynamicsKind, RejectsMismatchedFrameCounts) {
  Json job = RecordedJob();
  job["spec"]["trial"]["ground_reactions"]["frames"].erase(0);
  ExpectError(job, "/spec/trial/ground_reactions", "has 119 frames, the marker tracks have 120");
  Json stance = RecordedJob();
  stance["spec"]["trial"]["contacts"] = {{"stance", Json::array({Json::array({1, 1, 1, 1, 1})})}};
  ExpectError(stance, "/spec/trial/contacts/stance", "has 1 frames");
}

TEST(InverseDynamicsKind, RejectsBadModelAndOptionFields) {
  Json job = RecordedJob();
  job["spec"]["model"] = {{"prolegs", Json::array({{{"name", "TP"}, {"joint", 12}}})}};
  ExpectError(job, "/spec/model/prolegs/0/joint", "thorax boundary");
  job["spec"]["model"] = {{"prolegs", Json::array({{{"name", "A"}, {"joint", 3}}, {{"name", "B"}, {"joint", 4}}})}};
  ExpectError(job, "/spec/model/prolegs/1/joint", "two prolegs");
  job = RecordedJob();
  job["spec"]["inverse_dynamics"] = {{"mode", "fast"}};
  ExpectError(job, "/spec/inverse_dynamics/mode", "quasi_static");
  job["spec"]["inverse_dynamics"] = {{"mode", "dynamic"}, {"smoothing", {{"window", 5}, {"order", 5}}}};
  ExpectError(job, "/spec/inverse_dynamics/smoothing/order", "must be < window");
  job = RecordedJob();
  job["spec"]["trial"]["contacts"]["prolegs"].erase(2);
  ExpectError(job, "/spec/trial/contacts/prolegs", "'A5'");
}

TEST(InverseDynamicsKind, RejectsMarkersThatLeaveALinkUndetermined) {
  Json job = RecordedJob();
  Json markers = Json::array();
  for (int k = 0; k < 13; ++k) markers.push_back({{"link", k < 2 ? 1 : k}, {"axial_fraction", k == 0 ? 1.0 : 0.0}});
  markers[12]["link"] = 11;  // link 12 has none
  job["spec"]["model"] = {{"markers", markers}};
  ExpectError(job, "/spec/model/markers", "determine only");
}

TEST(InverseDynamicsKind, SyntheticBothModesReportsTheQuasiStaticTest) {
  const Json job = {{"kind", "inverse_dynamics"},
                    {"spec", {{"trial", {{"synthetic", {{"frames", 200}, {"marker_noise", 1e-5}}}}},
                              {"inverse_dynamics", {{"mode", "both"}}},
                              {"output", {{"series", false}}}}}};
  const Json r = RunJob(job);
  ASSERT_EQ(r["status"], "ok") << r.dump().substr(0, 500);
  EXPECT_EQ(r["result"]["inverse_dynamics"].size(), 2u);
  EXPECT_LT(std::abs(r["result"]["quasi_static_test"]["correlation_change_percent"]["y"].get<double>()), 5.0);
  EXPECT_LT(r["result"]["synthetic"]["max_joint_error"].get<double>(), 1e-4);
  EXPECT_EQ(RunJob(job)["result"], r["result"]);
}

TEST(InverseDynamicsKind, ReportsStatusAndResidualOfEveryFrame) {
  const Json r = RunJob(RecordedJob());
  ASSERT_EQ(r["status"], "ok");
  const Json& ik = r["result"]["inverse_kinematics"]["per_frame"];
  ASSERT_EQ(ik["status"].size(), static_cast<std::size_t>(kFrames));
  ASSERT_EQ(ik["max_marker_residual"].size(), static_cast<std::size_t>(kFrames));
  for (int f = 0; f < kFrames; ++f) {
    EXPECT_EQ(ik["status"][f], "converged") << f;
    EXPECT_LE(ik["rms_residual"][f].get<double>(), ik["max_marker_residual"][f].get<double>() + 1e-15) << f;
  }
  const Json& id = r["result"]["inverse_dynamics"][0]["per_frame"];
  ASSERT_EQ(id["status"].size(), static_cast<std::size_t>(kFrames));
  double worst = 0;
  for (int f = 0; f < kFrames; ++f) {
    EXPECT_EQ(id["status"][f], "converged") << f;
    worst = std::max(worst, id["equilibrium_residual"][f].get<double>());
  }
  EXPECT_DOUBLE_EQ(worst, r["result"]["inverse_dynamics"][0]["max_equilibrium_residual"].get<double>());
}

TEST(InverseDynamicsKind, AcceptsCapitalisedFrameColumnsAndChecksForcePlateTimes) {
  Json job = RecordedJob();
  const Json inline_result = RunJob(job)["result"]["inverse_dynamics"][0]["mean_correlation"];
  Json& t = job["spec"]["trial"];
  const Json marker_rows = t["markers"]["frames"], force_rows = t["ground_reactions"]["frames"];
  t["markers"] = {{"csv", Csv(marker_rows, "Frame")}};
  t["ground_reactions"] = {{"csv", Csv(force_rows, "FRAME")}};
  const Json r = RunJob(job);
  ASSERT_EQ(r["status"], "ok") << r.dump().substr(0, 500);
  EXPECT_NEAR(r["result"]["inverse_dynamics"][0]["mean_correlation"]["y"].get<double>(), inline_result["y"].get<double>(), 1e-9);
  // A force-plate table sampled at another rate (its time column in seconds, 200 Hz).
  std::string text = "time";
  for (std::size_t c = 0; c < force_rows[0].size(); ++c) text += ",c" + std::to_string(c);
  text += "\n";
  for (std::size_t f = 0; f < force_rows.size(); ++f) {
    std::ostringstream row;
    row << std::setprecision(17) << 0.005 * static_cast<double>(f);
    for (const auto& v : force_rows[f]) row << "," << v.get<double>();
    text += row.str() + "\n";
  }
  t["ground_reactions"] = {{"csv", text}};
  ExpectError(job, "/spec/trial/ground_reactions", "frame 1: time column gives t = 0.005 s");
}

std::filesystem::path WriteFile(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

TEST(InverseDynamicsKind, ReadsMarkerForcePlateAndContactFilesGivenByReference) {
  Json job = RecordedJob();
  const Json inline_result = RunJob(job)["result"];
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "caterpillar_file_refs" / "data";
  Json& t = job["spec"]["trial"];
  WriteFile(dir / "markers.csv", Csv(t["markers"]["frames"], "frame"));
  WriteFile(dir / "forces.csv", Csv(t["ground_reactions"]["frames"], "frame"));
  WriteFile(dir / "contacts.json", t["contacts"].dump());
  t["markers"] = {{"csv_file", "data/markers.csv"}};
  t["ground_reactions"] = {{"csv_file", (dir / "forces.csv").string()}};  // absolute
  t["contacts"] = {{"json_file", "data/contacts.json"}};
  // The engine never reads files: an unresolved reference is a typed error naming it.
  ExpectError(job, "/spec/trial/markers/csv_file", "read by the modeshaper CLI");
  ResolveFileReferences(job, dir.parent_path());
  EXPECT_TRUE(job["spec"]["trial"]["markers"].contains("csv"));
  EXPECT_FALSE(job["spec"]["trial"]["markers"].contains("csv_file"));
  const Json r = RunJob(job);
  ASSERT_EQ(r["status"], "ok") << r.dump().substr(0, 500);
  EXPECT_NEAR(r["result"]["inverse_dynamics"][0]["mean_correlation"]["y"].get<double>(),
              inline_result["inverse_dynamics"][0]["mean_correlation"]["y"].get<double>(), 1e-9);
  EXPECT_EQ(r["result"]["inverse_kinematics"]["status_counts"], inline_result["inverse_kinematics"]["status_counts"]);
}

TEST(InverseDynamicsKind, RejectsFileReferencesThatCannotBeRead) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "caterpillar_file_refs_bad";
  auto error_of = [&](Json job) {
    try {
      ResolveFileReferences(job, dir);
    } catch (const JobError& e) {
      return ErrorJson(e.error());
    }
    return Json();
  };
  Json job = RecordedJob();
  job["spec"]["trial"]["markers"] = {{"csv_file", "nowhere.csv"}};
  Json e = error_of(job);
  EXPECT_EQ(e["code"], "invalid_spec");
  EXPECT_EQ(e["path"], "/spec/trial/markers/csv_file");
  EXPECT_NE(e["message"].get<std::string>().find("no such file"), std::string::npos) << e.dump();
  WriteFile(dir / "broken.json", "{\"period\": 3.54,");
  job = RecordedJob();
  job["spec"]["trial"]["contacts"] = {{"json_file", "broken.json"}};
  e = error_of(job);
  EXPECT_EQ(e["path"], "/spec/trial/contacts/json_file");
  EXPECT_NE(e["message"].get<std::string>().find("not valid JSON"), std::string::npos) << e.dump();
  job["spec"]["trial"]["contacts"] = {{"json_file", "broken.json"}, {"period", 1}};
  EXPECT_NE(error_of(job)["message"].get<std::string>().find("only key"), std::string::npos);
  job = RecordedJob();
  job["spec"]["trial"]["markers"] = {{"csv_file", 3}};
  EXPECT_EQ(error_of(job)["path"], "/spec/trial/markers/csv_file");
}

TEST(InverseDynamicsKind, ShippedFileExampleMatchesTheInlineCsvExample) {
  const std::filesystem::path examples =
      std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "schemas" / "examples";
  auto load = [&](const char* name) {
    std::ifstream in(examples / name);
    return Json::parse(in);
  };
  Json files = load("inverse_dynamics_recorded_files.json");
  ResolveFileReferences(files, examples);
  Json inline_csv = load("inverse_dynamics_recorded_csv.json");
  inline_csv["spec"]["output"] = files["spec"]["output"];
  const Json a = RunJob(files), b = RunJob(inline_csv);
  ASSERT_EQ(a["status"], "ok") << a.dump().substr(0, 500);
  ASSERT_EQ(b["status"], "ok") << b.dump().substr(0, 500);
  EXPECT_EQ(a["result"]["frames"], 120);
  EXPECT_EQ(a["result"]["inverse_dynamics"], b["result"]["inverse_dynamics"]);
}

}  // namespace
}  // namespace modeshaper
