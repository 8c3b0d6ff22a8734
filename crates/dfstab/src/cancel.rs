//! Cooperative cancellation of long computations: a [`Token`] that another thread cancels (a
//! `Ctrl-C` handler, the Python bindings' signal watcher), polled by the library's long loops
//! through [`check`], which then return [`Error::Cancelled`].
//!
//! # Where the library polls
//!
//! [`check`] is called once per accepted or retried step of the ODE integrator
//! ([`crate::ode::Dop853`], so every simulation, orbit, Floquet and verification run), once per
//! node of a describing-function table ([`crate::balance::DfTable::new`]), once per Newton start of
//! the harmonic-balance search and once per step of the boundary continuation: every few
//! microseconds to a few milliseconds of work.
//!
//! # Which computation a token stops
//!
//! A token applies to the work run by [`run`]: the closure runs on a thread pool of its own whose
//! threads (and so every `rayon` parallel loop inside) see the token, so concurrent computations
//! on other threads, with other tokens or none, are not stopped. A code path that catches the
//! error and carries on (a verification row that records a failed run) only ends sooner; the
//! caller learns of the cancellation from [`Token::is_cancelled`], whatever the result.
//!
//! # Cost
//!
//! While no token anywhere is cancelled, [`check`] is one relaxed atomic load and a branch that
//! is never taken (inlined); the thread-local lookup happens only once some token is cancelled.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use crate::error::{Error, Result};

/// How many tokens are cancelled and still alive anywhere in the process.
static PENDING: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// The token of the computation this thread works for.
    static CURRENT: RefCell<Option<Token>> = const { RefCell::new(None) };
}

/// A cancellation request shared between the computation and whoever may stop it (cheap to
/// clone: all clones are the same request).
#[derive(Debug, Clone, Default)]
pub struct Token(Arc<Flag>);

#[derive(Debug, Default)]
struct Flag {
    cancelled: AtomicBool,
}

impl Drop for Flag {
    fn drop(&mut self) {
        if *self.cancelled.get_mut() {
            PENDING.fetch_sub(1, Ordering::SeqCst);
        }
    }
}

impl Token {
    /// A token that is not cancelled.
    pub fn new() -> Self {
        Token::default()
    }

    /// Asks the computations that hold this token to stop (idempotent; safe from any thread,
    /// though not from a signal handler: set an atomic there and call this from a thread).
    pub fn cancel(&self) {
        if !self.0.cancelled.swap(true, Ordering::SeqCst) {
            PENDING.fetch_add(1, Ordering::SeqCst);
        }
    }

    /// Whether [`Token::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.cancelled.load(Ordering::SeqCst)
    }
}

/// `Err(`[`Error::Cancelled`]`)` when the token of the computation this thread works for has
/// been cancelled; `Ok(())` otherwise, and always outside [`run`].
///
/// # Errors
///
/// [`Error::Cancelled`].
#[inline]
pub fn check() -> Result<()> {
    if PENDING.load(Ordering::Relaxed) == 0 {
        return Ok(());
    }
    check_current()
}

#[cold]
#[inline(never)]
fn check_current() -> Result<()> {
    CURRENT.with(|c| match &*c.borrow() {
        Some(t) if t.is_cancelled() => Err(Error::Cancelled),
        _ => Ok(()),
    })
}

/// Restores a thread's previous token when dropped.
struct Installed(Option<Token>);

impl Drop for Installed {
    fn drop(&mut self) {
        let prev = self.0.take();
        CURRENT.with(|c| *c.borrow_mut() = prev);
    }
}

fn install(token: Option<Token>) -> Installed {
    Installed(CURRENT.with(|c| std::mem::replace(&mut *c.borrow_mut(), token)))
}

/// Runs `f` as a computation that `token` stops: on a thread pool of its own (as many threads as
/// `rayon`'s global pool, `RAYON_NUM_THREADS`), every thread of which polls `token`, so the
/// `rayon` parallel loops inside `f` stop too. Results do not depend on the pool (the library's
/// output is the same for any number of threads).
///
/// If no thread pool can be made, `f` runs on the calling thread, where it still sees `token`
/// (its parallel loops then run on the global pool and do not).
pub fn run<R: Send>(token: &Token, f: impl FnOnce() -> R + Send) -> R {
    let handler_token = token.clone();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(rayon::current_num_threads())
        .thread_name(|i| format!("dfstab-cancellable-{i}"))
        .start_handler(move |_| {
            // The thread lives as long as the pool: the guard is never needed.
            std::mem::forget(install(Some(handler_token.clone())));
        })
        .build();
    match pool {
        Ok(pool) => pool.install(f),
        Err(_) => {
            let _guard = install(Some(token.clone()));
            f()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cancelled_token_stops_only_its_own_computation() {
        let token = Token::new();
        let other = Token::new();
        assert!(run(&token, check).is_ok());
        token.cancel();
        assert!(matches!(run(&token, check), Err(Error::Cancelled)));
        // Inside rayon's parallel loops of the computation too.
        let inner: Vec<Result<()>> = run(&token, || {
            use rayon::prelude::*;
            (0..64).into_par_iter().map(|_| check()).collect()
        });
        assert!(inner.iter().all(|r| matches!(r, Err(Error::Cancelled))));
        // Another computation, and code outside any, go on.
        assert!(run(&other, check).is_ok());
        assert!(check().is_ok());
        assert!(!other.is_cancelled() && token.is_cancelled());
    }

    #[test]
    fn a_long_simulation_stops_when_cancelled() {
        // A 10^5 s run of the paper's loop takes seconds; cancelled after 50 ms it returns
        // Error::Cancelled long before (no wall-time assertion: only the kind of error).
        let token = Token::new();
        let t2 = token.clone();
        let stopper = std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(50));
            t2.cancel();
        });
        let mut cfg = crate::simulate::SimConfig::new(0.4, 2.0, 20.0, 35.0);
        cfg.t_end = 1e5;
        let r = run(&token, || crate::simulate::simulate(&cfg));
        stopper.join().expect("the stopper thread");
        assert!(matches!(r, Err(Error::Cancelled)), "{:?}", r.map(|_| ()));
    }
}
