// The inverse_dynamics job kind: recorded trials as JSON and CSV, and typed errors for bad input.
#include <iomanip>
#include <sstream>

#include <gtest/gtest.h>

#include "modeshaper/caterpillar/synthetic.h"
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

}  // namespace
}  // namespace modeshaper
