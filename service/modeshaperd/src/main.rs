use clap::Parser;

fn main() {
    if let Err(e) = modeshaperd::run(modeshaperd::config::Flags::parse()) {
        eprintln!("modeshaperd: {e}");
        std::process::exit(2);
    }
}
