#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! One request round trip to an external method (protocol 1) for the seed's 13-station
//! reference trial with every board point: `identity` answers at once (what the protocol costs:
//! the request written as JSON, piped, parsed and answered by Python, the answer parsed and
//! checked), `minimal` is `examples/external/minimal.py` (Park-Martin in plain Python: the
//! protocol plus its own solve). The process is started before the timed loop and reused, as a
//! run reuses it.

use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use handeye_scenarios::calibrator::{SetUp, StationSet};
use handeye_scenarios::external::{ExternalMethod, request};
use handeye_scenarios::scenario::ExternalSection;
use handeye_solver::reference::ReferenceSetup;

/// Answers every request with identity transforms, reading each request in full.
const IDENTITY: &str = r#"import json, sys
I = [[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]]
for line in sys.stdin:
    json.loads(line)
    print(json.dumps({"base_from_cam": I, "flange_from_target": I}), flush=True)
"#;

fn round_trip(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let setup = ReferenceSetup::seed_protocol();
    let data = setup
        .observe_exact()
        .expect("the reference trial is observable");
    let request = request(
        "bench",
        0,
        (&data, SetUp::EyeToHand),
        StationSet::Spread,
        None,
    );
    let mut group = c.benchmark_group("external");
    for (name, command) in [
        (
            "identity",
            vec!["python3".to_string(), "-c".into(), IDENTITY.into()],
        ),
        (
            "minimal",
            vec!["python3".into(), "examples/external/minimal.py".into()],
        ),
    ] {
        let spec = ExternalSection {
            name: name.into(),
            command,
            dir: None,
            timeout_s: 60.0,
            stations: StationSet::Spread,
            setups: vec![SetUp::EyeToHand],
            cameras: vec![2],
        };
        let method = ExternalMethod::new(&spec, &root, SetUp::EyeToHand);
        method.solve(&request).expect("the client answers");
        group.bench_function(format!("{name}/13-stations"), |b| {
            b.iter(|| method.solve(&request).expect("the client answers"))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4));
    targets = round_trip
}
criterion_main!(benches);
