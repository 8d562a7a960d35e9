//! SIGINT and SIGTERM (docs/design.md section 4): the first asks the run to stop at its next
//! safe point (between stages, at an accumulation's resumable point, between melt steps and
//! between frames), where the file being written is finished, the checkpoint saved, and the
//! run exits with 130 (SIGINT) or 143 (SIGTERM) saying what is complete. A second signal
//! exits at once with the same status; a temporary file it leaves is removed by the next run.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Which signal asked the run to stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signal {
    /// Ctrl-C (exit status 130).
    Int,
    /// A batch system's or `kill`'s request (exit status 143).
    Term,
}

impl Signal {
    /// The conventional exit status: 128 + the signal's number.
    pub fn exit_code(self) -> u8 {
        match self {
            Signal::Int => 130,
            Signal::Term => 143,
        }
    }

    /// The signal's name.
    pub fn name(self) -> &'static str {
        match self {
            Signal::Int => "SIGINT",
            Signal::Term => "SIGTERM",
        }
    }
}

struct Flags {
    any: Arc<AtomicBool>,
    which: Arc<AtomicUsize>,
}

static FLAGS: OnceLock<Flags> = OnceLock::new();

/// Installs the handlers (once; later calls do nothing). A failure to install is not fatal:
/// the run then stops as the default handlers stop it.
pub fn install() {
    FLAGS.get_or_init(|| {
        let any = Arc::new(AtomicBool::new(false));
        let which = Arc::new(AtomicUsize::new(0));
        for (sig, code) in [
            (signal_hook::consts::SIGINT, 130),
            (signal_hook::consts::SIGTERM, 143),
        ] {
            // Registered first, so it runs first: a second signal exits at once.
            let _ = signal_hook::flag::register_conditional_shutdown(sig, code, any.clone());
            let _ = signal_hook::flag::register_usize(sig, which.clone(), sig as usize);
            let _ = signal_hook::flag::register(sig, any.clone());
        }
        Flags { any, which }
    });
}

/// The signal that asked the run to stop, if one has.
pub fn requested() -> Option<Signal> {
    let f = FLAGS.get()?;
    if !f.any.load(Ordering::SeqCst) {
        return None;
    }
    Some(
        if f.which.load(Ordering::SeqCst) == signal_hook::consts::SIGTERM as usize {
            Signal::Term
        } else {
            Signal::Int
        },
    )
}
