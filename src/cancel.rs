//! Stopping long work from outside: one shared flag ([`Cancel`]) that the
//! integrator's step loop and a design's preparation read ([`check`]), so
//! work nobody waits for any more (a design superseded by a newer edit, or
//! whose client has gone) stops within a step, not at the solver's next
//! iteration minutes later.
//!
//! Work runs under a flag with [`run`]: on a rayon pool made for it, whose
//! threads all read the flag (a helper thread the work starts takes the
//! flag and the pool along with [`carry`]). When the flag is raised, the
//! next [`check`] unwinds out of the work with a [`Cancelled`] payload
//! (`resume_unwind`: no panic hook runs, nothing is printed, every value
//! on the way is dropped; rayon hands it on to the thread that waits) and
//! [`run`] returns `Err(Cancelled)`. Work under no flag (the command line,
//! the library, the bindings) never stops: [`check`] does nothing there.

use std::cell::RefCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A flag shared by the work and whoever may stop it.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A flag not raised.
    pub fn new() -> Cancel {
        Cancel::default()
    }

    /// Ask the work to stop (at its next [`check`]).
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether the work was asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// The work was stopped by its flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cancelled;

/// What a thread works for: the flag, and the pool its parallel work
/// runs on (none on a pool's own threads, whose parallel work stays there).
#[derive(Clone)]
struct Context {
    flag: Cancel,
    pool: Option<Arc<rayon::ThreadPool>>,
}

thread_local! {
    static CURRENT: RefCell<Option<Context>> = const { RefCell::new(None) };
}

/// Set this thread's context for the length of `work`, catching its unwinding.
fn under<R>(context: Context, work: impl FnOnce() -> R) -> Result<R, Cancelled> {
    let outer = CURRENT.with(|c| c.replace(Some(context)));
    let out = catch_unwind(AssertUnwindSafe(work));
    CURRENT.with(|c| *c.borrow_mut() = outer);
    match out {
        Ok(value) => Ok(value),
        Err(payload) if payload.is::<Cancelled>() => Err(Cancelled),
        Err(payload) => resume_unwind(payload),
    }
}

/// Run `work` under `flag` on a pool of `threads` threads made for it:
/// its value, or `Err(Cancelled)` when the flag was raised and the work
/// reached a [`check`]. A panic of the work's own passes through; a pool
/// that cannot be made is an error in words.
pub fn run<R: Send>(
    flag: &Cancel,
    threads: usize,
    work: impl FnOnce() -> R + Send,
) -> std::result::Result<Result<R, Cancelled>, String> {
    let adopted = flag.clone();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .thread_name(|i| format!("kinshape-work-{i}"))
        .start_handler(move |_| {
            let context = Context {
                flag: adopted.clone(),
                pool: None,
            };
            CURRENT.with(|c| *c.borrow_mut() = Some(context));
        })
        .build()
        .map_err(|e| e.to_string())?;
    let pool = Arc::new(pool);
    let context = Context {
        flag: flag.clone(),
        pool: Some(Arc::clone(&pool)),
    };
    Ok(pool.install(|| under(context, work)))
}

/// This thread's flag and pool, for a helper thread it starts ([`Carried::run`]).
pub fn carry() -> Carried {
    Carried(CURRENT.with(|c| c.borrow().clone()))
}

/// A thread's flag and pool, carried to a helper thread.
pub struct Carried(Option<Context>);

impl Carried {
    /// Run `work` from a helper thread as the carrying thread would: on its
    /// pool (whose threads read its flag), or here under its flag. Cancelled
    /// work unwinds out of here to whoever joins the helper.
    pub fn run<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        match &self.0 {
            None => work(),
            Some(Context {
                pool: Some(pool), ..
            }) => pool.install(work),
            Some(context) => match under(context.clone(), work) {
                Ok(value) => value,
                Err(Cancelled) => resume_unwind(Box::new(Cancelled)),
            },
        }
    }
}

/// Stop here if the work this thread does was asked to stop.
#[inline]
pub fn check() {
    let raised = CURRENT.with(|c| c.borrow().as_ref().is_some_and(|c| c.flag.is_cancelled()));
    if raised {
        resume_unwind(Box::new(Cancelled));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn work_stops_at_the_first_check_after_the_flag_is_raised() {
        let flag = Cancel::new();
        let mut reached = 0;
        let out = run(&flag, 2, || {
            for i in 0..10 {
                if i == 3 {
                    flag.cancel();
                }
                check();
                reached = i;
            }
        });
        assert_eq!(out, Ok(Err(Cancelled)));
        assert_eq!(reached, 2);
        // Outside `run`, and under a flag not raised, checks do nothing.
        check();
        assert_eq!(run(&Cancel::new(), 1, || 7), Ok(Ok(7)));
    }

    #[test]
    fn parallel_work_and_a_helper_thread_stop_too() {
        let flag = Cancel::new();
        let out = run(&flag, 2, || {
            let carried = carry();
            std::thread::scope(|s| {
                s.spawn(|| {
                    carried.run(|| {
                        (0..64).into_par_iter().for_each(|i| {
                            if i == 40 {
                                flag.cancel();
                            }
                            std::thread::sleep(std::time::Duration::from_millis(1));
                            check();
                        })
                    })
                })
                .join()
                .unwrap_or_else(|payload| resume_unwind(payload))
            })
        });
        assert_eq!(out, Ok(Err(Cancelled)));
        // A helper without a flag to carry runs plainly.
        assert_eq!(carry().run(|| 5), 5);
    }

    #[test]
    fn another_panic_passes_through() {
        let out = catch_unwind(|| run(&Cancel::new(), 1, || panic!("its own")));
        assert!(out.is_err());
    }
}
