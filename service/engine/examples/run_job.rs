//! Runs one job file through the engine's C ABI and prints the result JSON.
//! Usage: cargo run -p modeshaper-engine --example run_job -- JOB.json
fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        eprintln!("usage: run_job JOB.json");
        std::process::exit(2);
    });
    let job = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        eprintln!("run_job: cannot read {path}: {e}");
        std::process::exit(2);
    });
    let mut progress = |f: f64, stage: &str| eprintln!("[{:3.0}%] {stage}", f * 100.0);
    println!("{}", modeshaper_engine::run_job(&job, Some(&mut progress), None));
}
