//! Criterion benchmarks of the handeye workspace live in `benches/`; run them with
//! `cargo bench -p handeye-benches`, and turn the results into the README table with
//! `python3 benches/table.py`.
