// The budget table's numbers: nearest-rank median / p99 / max and the verdict.
#include <gtest/gtest.h>

#include "executive/flight/budget.hpp"

namespace kestrel::flight {
namespace {

TEST(BudgetSummary, NearestRankPercentilesOfJobTimes) {
  std::vector<double> ms;
  for (int i = 200; i >= 1; --i) ms.push_back(i * 0.1);  // 0.1 .. 20.0 ms, unsorted
  const BudgetRow row = summarize_samples("mpc", 30, 19.85, ms);
  EXPECT_EQ(row.samples, 200);
  EXPECT_DOUBLE_EQ(row.median_ms, 10.0);  // rank ceil(0.5 * 200) = 100
  EXPECT_DOUBLE_EQ(row.p99_ms, 19.8);     // rank ceil(0.99 * 200) = 198
  EXPECT_DOUBLE_EQ(row.max_ms, 20.0);
  EXPECT_TRUE(row.within());
  EXPECT_FALSE(summarize_samples("mpc", 30, 19.7, ms).within());
}

TEST(BudgetSummary, ReportFailsWhenAnyRowIsOver) {
  BudgetReport report;
  report.rows.push_back(summarize_samples("a", 30, 5, {1, 2, 3}));
  EXPECT_TRUE(report.all_within());
  report.rows.push_back(summarize_samples("b", 30, 5, {4, 6, 7}));
  EXPECT_FALSE(report.all_within());
  EXPECT_NE(report.table().find("OVER BUDGET"), std::string::npos);
  EXPECT_NE(report.json().find("\"all_within_budget\": false"), std::string::npos);
}

}  // namespace
}  // namespace kestrel::flight
