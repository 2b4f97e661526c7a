//! `handeye methods`: every method a run can use, from the one registry the runner uses.

use std::path::Path;

use anyhow::Result;
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::Scenario;

use crate::console::outln;

/// Prints the methods of `scenario` (default: the built-in reference scenario): name, kind,
/// set-ups, camera counts, station set and description.
pub fn methods(scenario: Option<&Path>) -> Result<()> {
    let scenario = match scenario {
        Some(path) => Scenario::load(path)?,
        None => Scenario::reference(),
    };
    let experiment = Experiment::new(scenario, None, Some(1))?;
    let entries: Vec<_> = experiment.registry().iter().collect();
    let width = entries
        .iter()
        .map(|e| e.name.len())
        .max()
        .unwrap_or(0)
        .max(6)
        + 2;
    let setups_of = |entry: &handeye_scenarios::calibrator::Entry| {
        entry
            .method
            .setups()
            .iter()
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(",")
    };
    let setups_width = entries
        .iter()
        .map(|e| setups_of(e).len())
        .max()
        .unwrap_or(0)
        .max(7)
        + 2;
    let cameras_of = |entry: &handeye_scenarios::calibrator::Entry| {
        entry
            .method
            .cameras()
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(",")
    };
    outln!(
        "{:<width$}{:<10}{:<setups_width$}{:<9}{:<10}description",
        "method",
        "kind",
        "set-ups",
        "cameras",
        "stations"
    );
    for entry in entries {
        outln!(
            "{:<width$}{:<10}{:<setups_width$}{:<9}{:<10}{}",
            entry.name,
            entry.kind.name(),
            setups_of(entry),
            cameras_of(entry),
            entry.method.stations().name(),
            entry.method.description()
        );
    }
    outln!(
        "\nany method also runs after station rejection as NAME-robust (scenarios/README.md, \
         [robust])"
    );
    Ok(())
}
