//! Subcommands of the `mmp` binary.

pub mod bench;
pub mod demo;
pub mod eval;
pub mod gen;
pub mod highway;
pub mod interactive;
pub mod log;
pub mod plan;
pub mod plan_graph;
pub mod reward;
pub mod solve;
pub mod train;
pub mod words;

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Installs the Ctrl-C handler: the first SIGINT asks long runs to stop after the current
/// iteration (and write what they have); a second one exits at once.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: stopping after the current iteration (Ctrl-C again to abort)");
    });
}

/// Whether Ctrl-C was pressed.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}
