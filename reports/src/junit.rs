//! JUnit XML of the thresholds of runs, for CI dashboards.

use handeye_scenarios::runner::RunResult;

/// JUnit XML: one test suite per scenario, one test case per threshold (named
/// `method metric statistic <= limit`), failing with the measured value.
pub fn junit(results: &[RunResult]) -> Result<String, quick_junit::SerializeError> {
    use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
    let mut report = Report::new("handeye");
    for r in results {
        let mut suite = TestSuite::new(r.name.clone());
        for t in &r.thresholds {
            let name = format!("{} {} {} <= {}", t.method, t.metric, t.statistic, t.limit);
            let status = if t.passed {
                TestCaseStatus::success()
            } else {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                s.set_message(format!(
                    "{} {} {} = {} exceeds {}",
                    t.method,
                    t.metric,
                    t.statistic,
                    t.value
                        .map_or("none (no trial produced it)".into(), |v| format!("{v:.6}")),
                    t.limit
                ));
                s
            };
            suite.add_test_case(TestCase::new(name, status));
        }
        report.add_test_suite(suite);
    }
    report.to_string()
}
