// sigmactl load's figures: percentiles and the report's three forms; and
// the daemon port file it reads.
#include "cli/load/load_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/load/daemon_process.h"
#include "sigmad/error.h"

namespace sigmad::cli {
namespace {

TEST(PercentileTest, NearestRank) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_EQ(Percentile(v, 0.0), 1);
  EXPECT_EQ(Percentile(v, 0.5), 50);
  EXPECT_EQ(Percentile(v, 0.95), 95);
  EXPECT_EQ(Percentile(v, 0.99), 99);
  EXPECT_EQ(Percentile(v, 0.999), 100);
  EXPECT_EQ(Percentile(v, 1.0), 100);
  EXPECT_EQ(Percentile({}, 0.5), 0);
  EXPECT_EQ(Percentile({7}, 0.5), 7);
  EXPECT_EQ(Percentile({1, 2}, 0.5), 1);
  EXPECT_EQ(Percentile({1, 2}, 0.51), 2);
}

TEST(PercentileTest, SummarizeSortsFirst) {
  const LatencySummary s = Summarize({5, 1, 4, 2, 3});
  EXPECT_EQ(s.p50, 3);
  EXPECT_EQ(s.p95, 5);
  EXPECT_EQ(s.max, 5);
  const LatencySummary empty = Summarize({});
  EXPECT_EQ(empty.max, 0);
}

LoadReport Example() {
  LoadReport r;
  r.mode = "closed";
  r.sessions = 4;
  r.steps = 20;
  r.connections = 2;
  r.pipeline = 3;
  r.requests = 80;
  r.factors = 156;
  r.errors = 0;
  r.duration_s = 2.0;
  r.latency_ms = {1, 2, 3, 4, 5};
  r.server_cpu_s = 0.008;
  r.client_cpu_s = 0.002;
  return r;
}

TEST(LoadReportTest, JsonHasTheDocumentedFields) {
  const nlohmann::json j =
      nlohmann::json::parse(FormatLoadReport(Example(), "json"));
  EXPECT_DOUBLE_EQ(j["requests_per_s"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(j["factors_per_s"].get<double>(), 78.0);
  EXPECT_EQ(j["latency_ms"]["p50"], 1);
  EXPECT_EQ(j["latency_ms"]["p95"], 2);
  EXPECT_EQ(j["latency_ms"]["p99"], 3);
  EXPECT_EQ(j["latency_ms"]["p999"], 4);
  EXPECT_EQ(j["latency_ms"]["max"], 5);
  EXPECT_EQ(j["errors"], 0);
  EXPECT_EQ(j["requests"], 80);
  EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["server_cpu_us_per_request"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(j["client_cpu_us_per_request"].get<double>(), 25.0);
  EXPECT_EQ(j["pipeline"], 3);
  EXPECT_FALSE(j.contains("rate"));
  EXPECT_FALSE(j.contains("train_job"));
}

TEST(LoadReportTest, CsvIsAHeaderAndOneRowOfTheSameWidth) {
  std::istringstream in(FormatLoadReport(Example(), "csv"));
  std::string header, row, extra;
  ASSERT_TRUE(std::getline(in, header));
  ASSERT_TRUE(std::getline(in, row));
  EXPECT_FALSE(std::getline(in, extra));
  auto count = [](const std::string& s) {
    return std::count(s.begin(), s.end(), ',');
  };
  EXPECT_EQ(count(header), count(row));
  EXPECT_EQ(header.rfind("mode,", 0), 0u);
  EXPECT_EQ(row.rfind("closed,4,20,2,3,", 0), 0u);
  const std::string cpu =
      ",server_cpu_us_per_request,client_cpu_us_per_request";
  EXPECT_EQ(header.substr(header.size() - cpu.size()), cpu);
  EXPECT_EQ(row.substr(row.size() - 7), ",100,25");
}

TEST(LoadReportTest, AServerCpuNotReadIsNullEmptyOrUnknown) {
  LoadReport r = Example();
  r.server_cpu_s.reset();
  EXPECT_TRUE(LoadReportToJson(r)["server_cpu_us_per_request"].is_null());
  EXPECT_DOUBLE_EQ(
      LoadReportToJson(r)["client_cpu_us_per_request"].get<double>(), 25.0);
  const std::string csv = LoadReportToCsv(r);
  EXPECT_NE(csv.find(",5,,25\n"), std::string::npos) << csv;
  EXPECT_NE(LoadReportToText(r).find("server unknown  client 25.0"),
            std::string::npos);
  // No request answered: nothing to divide by.
  r.requests = 0;
  r.server_cpu_s = 0.5;
  EXPECT_EQ(r.server_cpu_us_per_request(), 0.0);
  EXPECT_EQ(r.client_cpu_us_per_request(), 0.0);
}

TEST(LoadReportTest, TextNamesThroughputAndPercentiles) {
  LoadReport r = Example();
  r.mode = "open";
  r.rate = 500;
  r.train_job = "j-1";
  r.train_job_state = "succeeded";
  const std::string text = FormatLoadReport(r, "text");
  for (const char* part : {"40.0 requests/s", "78.0 factors/s", "p99.9 4.000",
                           "open loop at 500", "j-1: succeeded", "errors: 0",
                           "cpu per request (us): server 100.0  client 25.0"}) {
    EXPECT_NE(text.find(part), std::string::npos) << part << "\n" << text;
  }
  EXPECT_THROW(FormatLoadReport(r, "xml"), InvalidArgumentError);
}

TEST(LoadReportTest, EveryFormNamesTheDaemonMeasured) {
  LoadReport own = Example();
  own.daemon = "127.0.0.1:40001";
  own.daemon_source = "own";
  LoadReport given = Example();
  given.daemon = "10.0.0.7:7474";
  given.daemon_source = "SIGMAD_ADDR";
  const nlohmann::json j = LoadReportToJson(given);
  EXPECT_EQ(j["daemon"], "10.0.0.7:7474");
  EXPECT_EQ(j["daemon_source"], "SIGMAD_ADDR");
  EXPECT_EQ(LoadReportToJson(own)["daemon_source"], "own");
  EXPECT_NE(LoadReportToText(own).find(
                "daemon 127.0.0.1:40001: its own, started for this run"),
            std::string::npos)
      << LoadReportToText(own);
  EXPECT_NE(LoadReportToText(given).find(
                "daemon 10.0.0.7:7474: the daemon at the address from "
                "SIGMAD_ADDR"),
            std::string::npos)
      << LoadReportToText(given);
  std::istringstream csv(LoadReportToCsv(given));
  std::string header, row;
  ASSERT_TRUE(std::getline(csv, header) && std::getline(csv, row));
  EXPECT_EQ(header.rfind("mode,sessions,steps,connections,pipeline,rate,"
                         "daemon,daemon_source,requests,",
                         0),
            0u)
      << header;
  EXPECT_EQ(row.rfind("closed,4,20,2,3,0,10.0.0.7:7474,SIGMAD_ADDR,80,", 0), 0u)
      << row;
}

TEST(LoadReportTest, ZeroDurationGivesZeroRates) {
  LoadReport r;
  EXPECT_EQ(r.requests_per_s(), 0.0);
  EXPECT_EQ(r.factors_per_s(), 0.0);
}

TEST(PortFileTest, DecimalLineOrHostPort) {
  EXPECT_EQ(ParsePortFile("7474\n"), 7474);
  EXPECT_EQ(ParsePortFile("40123"), 40123);
  EXPECT_EQ(ParsePortFile("127.0.0.1:5000\n"), 5000);
  EXPECT_EQ(ParsePortFile(""), 0);
  EXPECT_EQ(ParsePortFile("\n"), 0);
  EXPECT_EQ(ParsePortFile("0\n"), 0);
  EXPECT_EQ(ParsePortFile("70000"), 0);
  EXPECT_EQ(ParsePortFile("12a"), 0);
}

}  // namespace
}  // namespace sigmad::cli
