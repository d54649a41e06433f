// Feature models over the wire, against the real daemon on an ephemeral
// loopback port: factors carrying features into a session whose model
// reads them, the model coming back with its weights and formulas, the
// estimate the engine gives the same stream, a restart, the -32602 errors
// for what the factors do not carry (with the session left as it was), and
// learning a feature's weight. Every wait has a deadline.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "daemon_test_fixture.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/graph/factor_type.h"
#include "sigmad/proto/model_json.h"
#include "sigmad/solve/trajectory_replay.h"
#include "test_daemon.h"

namespace {

using nlohmann::json;
using sigmad_test::Client;
using sigmad_test::Daemon;
using sigmad_test::PoseJson;
using std::chrono::seconds;

constexpr std::size_t kOutlier = 20;  // the pose whose fix is 15 m off

// gps σₓ, σᵧ = 1 · exp(1 · hdop): a fix with hdop 4 counts 1/e⁸ as much.
json HdopModel() {
  return json::parse(R"({"odom": [0.1, 0.1, 0.1],
      "gps": {"sigma": [1, 1, 0.1],
              "features": {"x": {"hdop": 1}, "y": {"hdop": 1}}}})");
}

json PlainModel() {
  return json::parse(R"({"odom": [0.1, 0.1, 0.1], "gps": [1, 1, 0.1]})");
}

// A nav2d run whose gps fixes carry hdop 0, except the one at kOutlier:
// `offset` m off in x, with hdop 4.
sigmad::Trajectory HdopRun(const sigmad::Trajectory& nav2d,
                           double offset = 15.0) {
  sigmad::Trajectory run;
  run.name = nav2d.name;
  run.ground_truth = nav2d.ground_truth;
  for (std::size_t t = 0; t < nav2d.num_steps(); ++t) {
    std::vector<sigmad::Factor> step(nav2d.StepFactors(t).begin(),
                                     nav2d.StepFactors(t).end());
    for (sigmad::Factor& f : step) {
      if (f.type != sigmad::FactorType::kGps) continue;
      const bool outlier = t == kOutlier;
      if (outlier) {
        f.z = sigmad::SE2(f.z.x() + offset, f.z.y(), f.z.theta());
      }
      f.features.Set("hdop", outlier ? 4.0 : 0.0);
    }
    run.AddStep(step);
  }
  return run;
}

// Step t's factors as session.update takes them, each with its features.
json FactorsJson(const sigmad::Trajectory& run, std::size_t t) {
  json factors = json::array();
  for (const sigmad::Factor& f : run.StepFactors(t)) {
    json keys = json::array();
    for (int k = 0; k < f.arity(); ++k) keys.push_back(f.keys[k]);
    json j = {{"type", std::string(sigmad::FactorTypeName(f.type))},
              {"keys", keys},
              {"z", PoseJson(f.z)}};
    if (f.features.size() > 0) {
      for (int i = 0; i < f.features.size(); ++i) {
        j["features"][std::string(f.features.name(i))] = f.features.value(i);
      }
    }
    factors.push_back(std::move(j));
  }
  return factors;
}

json Update(const std::string& id, const sigmad::Trajectory& run,
            std::size_t begin, std::size_t end) {
  json poses = json::array();
  json factors = json::array();
  for (std::size_t t = begin; t < end; ++t) {
    poses.push_back({{"key", t}, {"gt", PoseJson(run.ground_truth[t])}});
    for (json& f : FactorsJson(run, t)) factors.push_back(std::move(f));
  }
  return {{"session", id}, {"poses", poses}, {"factors", factors}};
}

std::string Stream(Client& client, const sigmad::Trajectory& run,
                   const json& model, const std::string& tag) {
  const std::string id = client.Result(
      "session.create",
      {{"name", run.name}, {"tags", {tag}}, {"model", model}})["session"];
  for (std::size_t begin = 0; begin < run.num_steps(); begin += 5) {
    client.Result("session.update",
                  Update(id, run, begin, std::min(run.num_steps(), begin + 5)));
  }
  return id;
}

// The error of a call that must fail: {"code", "message", "data"}.
json ErrorOf(Client& client, const std::string& method, const json& params) {
  const json response = client.Call(method, params);
  EXPECT_TRUE(response.is_object() && response.contains("error"))
      << method << " → " << response.dump();
  return response.is_object() ? response.value("error", json()) : json();
}

// The distance in x of pose t between two estimates.
double XDistance(const json& a, const json& b, std::size_t t) {
  return std::abs(a["poses"][t]["pose"][0].get<double>() -
                  b["poses"][t]["pose"][0].get<double>());
}

class SigmadFeatures : public sigmad::testing::DaemonTest {
 protected:
  SigmadFeatures() : DaemonTest("sigmad_features_test_") {}
};

TEST_F(SigmadFeatures, ASessionWeighsEachFixByTheHdopItCarries) {
  const sigmad::Trajectory run = HdopRun(data_.trajectories[0]);
  std::string id;
  std::string plain;
  json estimate;
  {
    Daemon daemon(dir_, {});
    ASSERT_GT(daemon.port(), 0);
    Client client(daemon.port());
    id = Stream(client, run, HdopModel(), "hdop");
    plain = Stream(client, run, PlainModel(), "plain");

    // The model comes back with its weights and, for people, formulas.
    const json model = client.Result("model.get", {{"session", id}})["model"];
    EXPECT_EQ(model["gps"]["features"], HdopModel()["gps"]["features"]);
    EXPECT_EQ(model["gps"]["formulas"],
              json::parse(R"j({"x": "σ_x = 1 · exp(1 · hdop)",
                               "y": "σ_y = 1 · exp(1 · hdop)",
                               "theta": "σ_θ = 0.1"})j"));
    EXPECT_EQ(client.Result("session.info", {{"session", id}})["model"], model);

    // The 15 m fix barely moves the feature model's estimate from that of
    // the run without it; the plain model, which ignores hdop, is pulled
    // about a metre towards it.
    const std::string clean = Stream(
        client, HdopRun(data_.trajectories[0], 0.0), PlainModel(), "clean");
    estimate = client.Result("session.estimate", {{"session", id}});
    const json pulled = client.Result("session.estimate", {{"session", plain}});
    const json reference =
        client.Result("session.estimate", {{"session", clean}});
    EXPECT_LT(XDistance(estimate, reference, kOutlier), 0.2);
    EXPECT_GT(XDistance(pulled, reference, kOutlier), 0.8);
    // Exactly the engine's replay of the same stream under the same model.
    const sigmad::ObservationModel parsed =
        sigmad::ObservationModelFromJson(HdopModel(), "model");
    sigmad::Isam2 smoother;
    sigmad::ReplayResult replay;
    sigmad::ReplayTrajectory(run, &parsed, &smoother, &replay);
    for (std::size_t t = 0; t < replay.smoothed.size(); ++t) {
      const json& pose = estimate["poses"][t]["pose"];
      EXPECT_NEAR(pose[0].get<double>(), replay.smoothed[t].x(), 1e-9) << t;
      EXPECT_NEAR(pose[1].get<double>(), replay.smoothed[t].y(), 1e-9) << t;
    }
    // set_model re-evaluates the stored factors' features: the plain
    // session given the feature model agrees with the feature session.
    client.Result("session.set_model",
                  {{"session", plain}, {"model", HdopModel()}});
    const json replayed =
        client.Result("session.estimate", {{"session", plain}});
    for (std::size_t t = 0; t < run.num_steps(); ++t) {
      EXPECT_NEAR(replayed["poses"][t]["pose"][0].get<double>(),
                  estimate["poses"][t]["pose"][0].get<double>(), 1e-9)
          << t;
    }
  }
  // After kill -9 the features come back with the factors: from the log,
  // and from the snapshot set_model left.
  Daemon again(dir_, {});
  ASSERT_GT(again.port(), 0);
  Client client(again.port());
  EXPECT_EQ(client.Result("session.estimate", {{"session", id}}), estimate);
  const json restored = client.Result("session.estimate", {{"session", plain}});
  for (std::size_t t = 0; t < run.num_steps(); ++t) {
    EXPECT_NEAR(restored["poses"][t]["pose"][0].get<double>(),
                estimate["poses"][t]["pose"][0].get<double>(), 1e-9)
        << t;
  }
  EXPECT_TRUE(
      client.Result("model.get", {{"session", id}})["model"]["gps"].contains(
          "features"));
}

TEST_F(SigmadFeatures, WhatTheFactorsDoNotCarryIsRefusedAndChangesNothing) {
  const sigmad::Trajectory run = HdopRun(data_.trajectories[0]);
  Daemon daemon(dir_, {});
  ASSERT_GT(daemon.port(), 0);
  Client client(daemon.port());
  const std::string id =
      client.Result("session.create", {{"model", HdopModel()}})["session"];
  client.Result("session.update", Update(id, run, 0, 10));
  const json info = client.Result("session.info", {{"session", id}});
  const json estimate = client.Result("session.estimate", {{"session", id}});

  // Poses 10 and 11, the fix of 11 without its hdop: nothing is applied.
  json update = Update(id, run, 10, 12);
  json& factors = update["factors"];
  ASSERT_EQ(factors[3]["type"], "gps");
  factors[3].erase("features");
  json error = ErrorOf(client, "session.update", update);
  EXPECT_EQ(error["code"], -32602);
  EXPECT_EQ(error["message"],
            "params.factors[3].features: the model reads feature hdop, but "
            "the gps factor on pose 11 carries no \"hdop\"");
  EXPECT_EQ(error["data"], json({{"field", "params.factors[3].features"}}));
  EXPECT_EQ(client.Result("session.info", {{"session", id}}), info);
  EXPECT_EQ(client.Result("session.estimate", {{"session", id}}), estimate);

  // A bad name, a sixth feature: refused while parsing.
  factors[3]["features"] = {{"HDOP", 1}};
  error = ErrorOf(client, "session.update", update);
  EXPECT_EQ(error["code"], -32602);
  EXPECT_EQ(error["data"],
            json({{"field", "params.factors[3].features.HDOP"}}));
  factors[3]["features"] = {{"a", 1}, {"b", 1}, {"c", 1}, {"d", 1}, {"e", 1}};
  error = ErrorOf(client, "session.update", update);
  EXPECT_EQ(error["message"],
            "params.factors[3].features: a factor carries at most 4 features, "
            "got 5");

  // A model reading what the stream lacks: refused, the model kept.
  json sats = HdopModel();
  sats["odom"] = {{"sigma", {0.1, 0.1, 0.1}},
                  {"features", {{"x", {{"sats", 0.1}}}}}};
  error =
      ErrorOf(client, "session.set_model", {{"session", id}, {"model", sats}});
  EXPECT_EQ(error["code"], -32602);
  EXPECT_EQ(error["message"],
            "params.model: the model reads feature sats, but the odom factor "
            "on pose 1 carries no \"sats\"");
  EXPECT_EQ(error["data"], json({{"field", "params.model"}}));
  EXPECT_EQ(client.Result("session.info", {{"session", id}}), info);

  // A feature the type cannot have: refused at session.create.
  json dist = HdopModel();
  dist["gps"]["features"]["x"] = {{"dist", 1}};
  error = ErrorOf(client, "session.create", {{"model", dist}});
  EXPECT_EQ(error["message"],
            "params.model.gps.features.x.dist: feature dist is of relative "
            "motion (odom, between), not of gps");
  EXPECT_EQ(error["data"],
            json({{"field", "params.model.gps.features.x.dist"}}));

  // The request, mended, goes through.
  factors[3]["features"] = {{"hdop", 0.0}};
  EXPECT_EQ(client.Result("session.update", update)["poses"], 12);
}

TEST_F(SigmadFeatures, LearningWhatTheSessionsDoNotCarryIsRefusedAtOnce) {
  const sigmad::Trajectory run = HdopRun(data_.trajectories[0]);
  Daemon daemon(dir_, {});
  ASSERT_GT(daemon.port(), 0);
  Client client(daemon.port());
  const std::string id =
      client.Result("session.create", {{"model", HdopModel()}})["session"];
  client.Result("session.update", Update(id, run, 0, 10));
  json sats = HdopModel();
  sats["odom"] = {{"sigma", {0.1, 0.1, 0.1}},
                  {"features", {{"x", {{"sats", 0.1}}}}}};
  // Learning a weight of a feature the sessions do not carry, or of a bad
  // name, or with a model reading one: refused before any job starts.
  json error = ErrorOf(client, "learn.start",
                       {{"train", {{"sessions", {id}}}},
                        {"method", "fd"},
                        {"init", HdopModel()},
                        {"learn", {"gps.sigma", "odom.x@sats"}}});
  EXPECT_EQ(error["message"],
            "params.learn: odom.x@sats: the model reads feature sats, but the "
            "odom factor on pose 1 carries no \"sats\" (session \"" +
                id + "\")");
  EXPECT_EQ(error["data"], json({{"field", "params.learn"}}));
  error = ErrorOf(client, "learn.start",
                  {{"train", {{"sessions", {id}}}},
                   {"method", "fd"},
                   {"learn", {"gps.x@Hdop"}}});
  EXPECT_EQ(error["data"], json({{"field", "params.learn"}}));
  error = ErrorOf(
      client, "learn.gradient",
      {{"train", {{"sessions", {id}}}}, {"model", sats}, {"method", "fd"}});
  EXPECT_EQ(error["message"],
            "params.model: the model reads feature sats, but the odom factor "
            "on pose 1 carries no \"sats\" (session \"" +
                id + "\")");
  EXPECT_EQ(error["data"], json({{"field", "params.model"}}));
  EXPECT_EQ(client.Result("job.list")["jobs"], json::array());
}

TEST_F(SigmadFeatures, LearnsAFeaturesWeightThroughTheDaemon) {
  Daemon daemon(dir_, {"--job-threads", "1"});
  ASSERT_GT(daemon.port(), 0);
  Client client(daemon.port());
  // Fixes with hdop 2 are 3 m off (alternating sides); with hdop 0 as
  // generated. A larger σ at hdop 2 tracks better: the weight grows.
  for (int k = 0; k < 2; ++k) {
    sigmad::Trajectory run = data_.trajectories[k];
    sigmad::Trajectory marked;
    marked.name = run.name;
    marked.ground_truth = run.ground_truth;
    for (std::size_t t = 0; t < run.num_steps(); ++t) {
      std::vector<sigmad::Factor> step(run.StepFactors(t).begin(),
                                       run.StepFactors(t).end());
      for (sigmad::Factor& f : step) {
        if (f.type != sigmad::FactorType::kGps) continue;
        const bool bad = t % 3 == 1;
        const double off = bad ? (t % 2 == 0 ? 3.0 : -3.0) : 0.0;
        f.z = sigmad::SE2(f.z.x() + off, f.z.y() - off, f.z.theta());
        f.features.Set("hdop", bad ? 2.0 : 0.0);
      }
      marked.AddStep(step);
    }
    Stream(client, marked, PlainModel(), "train");
  }
  const std::string job = client.Result(
      "learn.start",
      {{"train", {{"tag", "train"}}},
       {"method", "fd"},
       {"optimizer", "lm"},
       {"iterations", 5},
       {"init", PlainModel()},
       {"learn", {"gps.x", "gps.y", "gps.x@hdop", "gps.y@hdop"}}})["job"];
  const json done = client.Result(
      "job.wait", {{"job", job}, {"timeout_s", 120}}, seconds(150));
  ASSERT_EQ(done["state"], "succeeded") << done.dump();
  const json model = client.Result("model.get", {{"job", job}})["model"];
  const json& weights = model["gps"]["features"];
  ASSERT_TRUE(weights.contains("x")) << model.dump();
  EXPECT_GT(weights["x"]["hdop"].get<double>(), 0.0) << model.dump();
  EXPECT_GT(weights["y"]["hdop"].get<double>(), 0.0) << model.dump();
  EXPECT_TRUE(
      model["gps"]["formulas"]["x"].get<std::string>().starts_with("σ_x = "));
  // The history names the weights as learn does.
  const json history = client.Result("job.get", {{"job", job}})["history"];
  ASSERT_FALSE(history.empty());
  EXPECT_TRUE(history[0]["theta"].contains("gps.y@hdop")) << history.dump();
  // The learned model can be given back to a session.
  const std::string id = client.Result(
      "session.list", {{"tag", "train"}})["sessions"][0]["session"];
  EXPECT_EQ(client.Result("session.set_model",
                          {{"session", id}, {"model", model}})["poses"],
            30);
}

}  // namespace
