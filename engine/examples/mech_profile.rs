//! Where a study's run spends its time, phase by phase (collecting the system, the kinematic
//! solve, the kinematic outputs, the assembly of the equilibrium equations, the recruitment,
//! the force outputs; and the muscles' paths inside those), on an AMMR main file.
//! `ANYSCRIPT_CORPUS=... cargo run --release -p engine --example mech_profile -- [RELATIVE_MAIN [STUDY [OPERATION [ROUNDS]]]]`
//!
//! The main file is relative to the corpus's AMMR folder (default
//! `Application/Examples/StandingModel/StandingModel.Main.any`), the study `Main.Study`, the
//! operation `InverseDynamics`, 2 rounds (the first warms the caches and the disk).
//! `SERIES=Main.Study.t,...` prints those scalar series of each round as well. Where the
//! system has `/proc/self/stat` (Linux), each round's CPU time (every thread's, user and
//! system) is printed beside its wall time: on a shared machine it says what the step costs
//! when the wall time says mostly how long it waited for a core.

#[path = "common/ammr.rs"]
mod ammr;
#[allow(dead_code)]
mod common;

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use engine::mech::{self, Operation, timing};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let main = args.first().map_or(
        "Application/Examples/StandingModel/StandingModel.Main.any",
        String::as_str,
    );
    let study = args.get(1).map_or("Main.Study", String::as_str);
    let operation = args
        .get(2)
        .map_or(Some(Operation::InverseDynamics), |name| {
            Operation::from_name(name)
        });
    let Some(operation) = operation else {
        eprintln!("unknown operation {:?}", args.get(2));
        std::process::exit(2);
    };
    let rounds: usize = args.get(3).and_then(|r| r.parse().ok()).unwrap_or(2);
    let Some(folder) = ammr::ammr_folder() else {
        return;
    };
    let start = Instant::now();
    let analysis = match ammr::analyse(&folder, main) {
        Ok(analysis) => analysis,
        Err(text) => {
            eprintln!("{text}");
            ammr::clean_up();
            std::process::exit(1);
        }
    };
    println!(
        "{main}: analysed in {:.0} ms",
        start.elapsed().as_secs_f64() * 1e3
    );
    for round in 0..rounds {
        timing::reset();
        let cancel = AtomicBool::new(false);
        let cpu_before = process_cpu_ms();
        let result = mech::run(&analysis, study, operation, &cancel, &mut |_, _| {});
        let cpu = match (cpu_before, process_cpu_ms()) {
            (Some(before), Some(after)) => format!(" ({:.0} ms of CPU)", after - before),
            _ => String::new(),
        };
        println!(
            "round {round}: {} {:?}, {} steps in {:.0} ms{cpu}",
            result.operation, result.status, result.steps, result.elapsed_ms
        );
        for message in result
            .messages
            .iter()
            .filter(|m| m.severity == engine::diagnostics::Severity::Error)
        {
            println!("  {}", message.message);
        }
        if let Some(activity) = result.numbers(&format!("{study}.MaxMuscleActivity")) {
            println!("  largest activity per step: {activity:?}");
        }
        // `SERIES=name,name` prints those series too (the validation's figures).
        for name in std::env::var("SERIES").unwrap_or_default().split(',') {
            if let Some(values) = result.numbers(name) {
                println!("  {name}: {values:?}");
            }
        }
        for (phase, time, calls) in timing::totals() {
            println!(
                "  {:<30} {:>9.1} ms  ({calls} calls)",
                phase.name(),
                time.as_secs_f64() * 1e3
            );
        }
    }
    ammr::clean_up();
}

/// The process's CPU time so far (every thread's, user and system), in ms, from
/// `/proc/self/stat` (fields 14 and 15, in ticks of 1/100 s, Linux's `USER_HZ`); `None` where
/// there is no such file or it does not parse.
fn process_cpu_ms() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks = |k: usize| fields.get(k)?.parse::<f64>().ok();
    // Fields 14 and 15 of the whole line are the 12th and 13th after the name.
    Some((ticks(11)? + ticks(12)?) * 10.0)
}
