//! The free-space fast path against the solver every tick: `blindgrasp bench`'s scenario,
//! then a campaign slice — the same settings, seeds and method run twice, once with
//! `SimConfig::free_space_fast_path` off — each run's outcome compared, and each
//! experiment's success rate with its interval.
//!
//! ```sh
//! cargo run --release -p blindgrasp-experiments --example fast_path -- tuned shape pairs triples
//! ```
//! (method, then experiments, and a number for repetitions per setting, 1 if none; runs in
//! `/tmp`).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use blindgrasp_experiments::Simulation;
use blindgrasp_experiments::campaign::{Campaign, Sensors};
use blindgrasp_experiments::protocol::Experiment;
use blindgrasp_experiments::records::{RunRecord, Runs};
use blindgrasp_experiments::summary::summarize;
use blindgrasp_method::Method;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;

fn campaign(method: &Method, experiments: &[Experiment], reps: usize, fast: bool) -> Campaign {
    let workcell = Arc::new(Workcell::default());
    let mut simulation = Simulation::new(&workcell, World::physical());
    simulation.config.free_space_fast_path = fast;
    let out = PathBuf::from(format!(
        "/tmp/blindgrasp-fast-path-{}-{}",
        method.name,
        if fast { "on" } else { "off" }
    ));
    let _ = std::fs::remove_dir_all(&out);
    Campaign {
        experiments: experiments.to_vec(),
        method: method.clone(),
        baseline: Method::named("baseline").expect("a preset"),
        sensors: Sensors::preset("lab").expect("a preset"),
        repetitions: Some(reps),
        quick: false,
        shard: None,
        jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
        out,
        max_runs: None,
        random_tables: blindgrasp_experiments::random_tables::Tables::DEFAULT,
        simulation,
    }
}

fn records(campaign: &Campaign) -> BTreeMap<(String, String, usize), RunRecord> {
    let runs = Runs::read(&campaign.runs_path()).expect("the runs just written");
    runs.sorted_records()
        .into_iter()
        .map(|r| ((r.experiment.clone(), r.setting.clone(), r.repetition), r))
        .collect()
}

/// A run's result without what differs between two runs of the same physics.
fn outcome(record: &RunRecord) -> serde_json::Value {
    let mut raw = record.result.raw.clone();
    if let Some(map) = raw.as_object_mut() {
        for volatile in ["wall_time_s", "commit"] {
            map.remove(volatile);
        }
    }
    raw
}

fn main() {
    let mut args = std::env::args().skip(1);
    let method = Method::named(&args.next().unwrap_or("tuned".into())).expect("a method name");
    let (numbers, names): (Vec<String>, Vec<String>) =
        args.partition(|a| a.chars().all(|c| c.is_ascii_digit()));
    let reps = numbers.first().map_or(1, |n| n.parse().expect("a count"));
    let experiments: Vec<Experiment> = names
        .iter()
        .map(|name| Experiment::from_name(name).expect("an experiment name"))
        .collect();
    for fast in [true, false] {
        let workcell = Arc::new(Workcell::default());
        let config = blindgrasp_sim::SimConfig {
            free_space_fast_path: fast,
            ..Default::default()
        };
        let bench = blindgrasp_sim::bench::run_bench(&workcell, &World::physical(), config)
            .expect("the bench runs");
        println!(
            "bench, fast path {}: {:.3} simulated s, {} solver steps, {} skin samples, {} collision and {} force-limit stops",
            if fast { "on" } else { "off" },
            bench.sim_time_s,
            bench.physics_steps,
            bench.skin_samples,
            bench.collision_stops,
            bench.force_limit_stops
        );
    }
    let mut by_path = Vec::new();
    for fast in [true, false] {
        let campaign = campaign(&method, &experiments, reps, fast);
        let started = Instant::now();
        campaign.run(&|_| {}).expect("the campaign runs");
        println!(
            "fast path {}: {} runs in {:.0} s wall",
            if fast { "on" } else { "off" },
            campaign.plan().len(),
            started.elapsed().as_secs_f64()
        );
        by_path.push(records(&campaign));
    }
    let (on, off) = (&by_path[0], &by_path[1]);
    let identical = on
        .iter()
        .filter(|(key, r)| off.get(*key).is_some_and(|o| outcome(o) == outcome(r)))
        .count();
    println!("{identical} of {} runs identical in every field", on.len());
    for (key, r) in on {
        let Some(o) = off.get(key) else { continue };
        let (a, b) = (&r.result.view, &o.result.view);
        if a.placed() != b.placed() {
            println!(
                "  {} {} rep {}: placed {} with the fast path, {} without",
                key.0,
                key.1,
                key.2,
                a.placed(),
                b.placed()
            );
        }
    }
    let [on, off] = [on, off].map(|m| summarize(&m.values().cloned().collect::<Vec<_>>()));
    println!("| experiment | fast path on | off |\n|---|---|---|");
    for (name, with) in &on {
        let rate = |s: &blindgrasp_experiments::summary::ExperimentSummary| {
            let r = &s.overall.success;
            format!(
                "{:.1} % ({:.1}–{:.1})",
                100.0 * r.rate,
                100.0 * r.low_95,
                100.0 * r.high_95
            )
        };
        println!("| {name} | {} | {} |", rate(with), rate(&off[name]));
    }
}
