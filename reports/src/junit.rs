//! JUnit XML of the thresholds of runs, for CI dashboards.

use handeye_scenarios::runner::RunResult;

/// JUnit XML: one test suite per scenario, one test case per threshold (named
/// `method metric statistic <= limit`), failing with the measured value, as the exit code
/// does; every method's failures and warnings in the suite's system-err.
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
                let failures = r
                    .summaries
                    .iter()
                    .find(|s| s.method == t.method && s.failed > 0)
                    .map_or(String::new(), |s| {
                        format!(
                            "; {} of {} trials failed, the first: {}",
                            s.failed,
                            s.solved + s.failed,
                            s.first_failure.as_deref().unwrap_or("-")
                        )
                    });
                s.set_message(format!(
                    "{} {} {} = {} exceeds {}{failures}",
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
        let notes: Vec<String> = r
            .summaries
            .iter()
            .flat_map(|s| s.failure_line().into_iter().chain(s.warning_line()))
            .collect();
        if !notes.is_empty() {
            suite.set_system_err(notes.join("\n"));
        }
        report.add_test_suite(suite);
    }
    report.to_string()
}

/// JUnit XML of a run that could not be run (bad input, a broken set-up: exit 2): one test case
/// `handeye run` in error with `message`, so CI shows why.
pub fn error_report(message: &str) -> Result<String, quick_junit::SerializeError> {
    use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
    let mut status = TestCaseStatus::non_success(NonSuccessKind::Error);
    status.set_message(message);
    let mut suite = TestSuite::new("handeye");
    suite.add_test_case(TestCase::new("handeye run", status));
    let mut report = Report::new("handeye");
    report.add_test_suite(suite);
    report.to_string()
}
