//! modeshaperd: the modeshaper design server. Clients send engine jobs over DDS; the server
//! admits them into a bounded queue, runs them on a worker pool through the engine's C ABI,
//! keeps every job in a SQLite store and publishes status and results as keyed durable state.
//! See docs/service.md.
pub mod bus;
pub mod config;
pub mod http;
pub mod job;
pub mod metrics;
pub mod retention;
pub mod server;
pub mod spin;
pub mod store;

use config::{Config, LogFormat};

fn init_logs(cfg: &Config) {
    let filter = tracing_subscriber::EnvFilter::try_new(&cfg.log).unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr);
    match cfg.log_format {
        LogFormat::Json => builder.json().init(),
        LogFormat::Text => builder.init(),
    }
}

/// Parses the configuration, starts the runtime and serves until SIGTERM.
pub fn run(flags: config::Flags) -> Result<(), String> {
    let check_only = flags.check_config;
    let cfg = Config::load(flags)?;
    if check_only {
        println!("modeshaperd: configuration ok\n{cfg:#?}");
        return Ok(());
    }
    init_logs(&cfg);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("modeshaperd")
        .enable_all()
        .build()
        .map_err(|e| format!("tokio: {e}"))?;
    let outcome = runtime.block_on(server::run(cfg));
    // Blocking tasks still running (a republish after restart, say) do not hold the exit up.
    runtime.shutdown_timeout(std::time::Duration::from_secs(2));
    outcome
}
