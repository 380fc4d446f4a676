//! Who may solve now: one running design per client (a newer design from
//! the same client cancels the older one, by raising its cancellation flag,
//! which its simulations read at every step) and a global cap on
//! concurrent solves, so a busy page cannot take the machine. The guards
//! own what they hold (they outlive the request's handler: a slot is held
//! until the answer has been delivered).

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use crate::cancel::Cancel;

/// Clients remembered at most; past this, idle ones are forgotten.
const MAX_CLIENTS: usize = 256;

/// The longest a waiting design sleeps between looks at its own flag (a
/// client that went away while it waited gives up within this).
const LOOK: Duration = Duration::from_millis(20);

/// One client's designs: the newest generation asked for, whether one is
/// running, and a signal when that one ends or a newer one is asked for
/// (so a waiting design starts, or gives up, at once rather than at a poll).
#[derive(Default)]
struct Client {
    latest: AtomicU64,
    running: Mutex<bool>,
    changed: Condvar,
    /// The flags of its designs of the latest generation (older ones are raised).
    flags: Mutex<Vec<(u64, Cancel)>>,
}

impl Client {
    fn running(&self) -> MutexGuard<'_, bool> {
        self.running.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Raise the flag of every design older than the latest; remember `own`'s.
    fn supersede_older(&self, generation: u64, own: &Cancel) {
        let latest = self.latest.load(Ordering::SeqCst);
        let mut flags = self.flags.lock().unwrap_or_else(|e| e.into_inner());
        flags.push((generation, own.clone()));
        flags.retain(|(g, flag)| {
            if *g == latest {
                true
            } else {
                flag.cancel();
                false
            }
        });
    }
}

/// The solves of every client.
pub struct Jobs {
    clients: Mutex<HashMap<String, Arc<Client>>>,
    slots: Mutex<usize>,
    freed: Condvar,
}

/// Why a solve did not get to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refused {
    /// A newer design from the same client arrived while this one waited.
    Superseded,
    /// Every solve slot stayed taken for the whole wait.
    Busy,
}

/// A design's place: whether a newer one from its client has superseded it,
/// and its cancellation flag (raised then, or when its client has gone).
pub struct Ticket {
    client: Arc<Client>,
    generation: u64,
    flag: Cancel,
}

impl Ticket {
    /// A newer design from the same client was asked for.
    pub fn superseded(&self) -> bool {
        self.client.latest.load(Ordering::SeqCst) != self.generation
    }

    /// The design's cancellation flag.
    pub fn flag(&self) -> &Cancel {
        &self.flag
    }

    /// Superseded, or its flag raised otherwise (the client went away).
    fn given_up(&self) -> bool {
        self.superseded() || self.flag.is_cancelled()
    }
}

/// One global solve slot, held while a solve runs and its answer is sent.
pub struct Slot {
    jobs: Arc<Jobs>,
}

/// Held while a design runs: its client's turn and one global slot.
pub struct Running {
    _slot: Slot,
    _turn: Turn,
}

/// A client's turn to run its design; ending it wakes the next one waiting.
struct Turn {
    client: Arc<Client>,
}

impl Drop for Turn {
    fn drop(&mut self) {
        *self.client.running() = false;
        self.client.changed.notify_all();
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        let mut free = self.jobs.slots.lock().unwrap_or_else(|e| e.into_inner());
        *free += 1;
        self.jobs.freed.notify_all();
    }
}

impl Jobs {
    /// At most `cap` (≥ 1) solves at once.
    pub fn new(cap: usize) -> Jobs {
        Jobs {
            clients: Mutex::new(HashMap::new()),
            slots: Mutex::new(cap.max(1)),
            freed: Condvar::new(),
        }
    }

    /// A new design from `client`, stopped by `flag`: every older one of
    /// it is superseded (and its flag raised). Older is by `edit`, the
    /// client's own count of its edits, when it gives one (its requests, on
    /// connections of their own, may arrive in another order than they were
    /// sent: an edit counted lower than one already seen is superseded at
    /// once); otherwise by arrival.
    pub fn ticket(&self, client: &str, edit: Option<u64>, flag: Cancel) -> Ticket {
        let mut clients = self.clients.lock().unwrap_or_else(|e| e.into_inner());
        if clients.len() >= MAX_CLIENTS && !clients.contains_key(client) {
            clients.retain(|_, c| Arc::strong_count(c) > 1);
        }
        let entry = clients.entry(client.to_string()).or_default().clone();
        drop(clients);
        let generation = match edit {
            Some(n) => {
                entry.latest.fetch_max(n, Ordering::SeqCst);
                n
            }
            None => entry.latest.fetch_add(1, Ordering::SeqCst) + 1,
        };
        // The running design stops at its next step; older designs waiting
        // for their turn give up now.
        entry.supersede_older(generation, &flag);
        drop(entry.running());
        entry.changed.notify_all();
        drop(self.slots.lock().unwrap_or_else(|e| e.into_inner()));
        self.freed.notify_all();
        Ticket {
            client: entry,
            generation,
            flag,
        }
    }

    /// Wait (at most `wait`) until this client's older design has stopped
    /// and a global slot is free; give up as soon as the ticket is
    /// superseded or its flag raised.
    pub fn run(self: &Arc<Self>, ticket: &Ticket, wait: Duration) -> Result<Running, Refused> {
        let deadline = Instant::now() + wait;
        let client = &*ticket.client;
        let mut running = client.running();
        while *running {
            if ticket.given_up() {
                return Err(Refused::Superseded);
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(Refused::Busy);
            }
            running = client
                .changed
                .wait_timeout(running, (deadline - now).min(LOOK))
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        if ticket.given_up() {
            return Err(Refused::Superseded);
        }
        *running = true;
        drop(running);
        let turn = Turn {
            client: Arc::clone(&ticket.client),
        };
        let slot = self.wait_for_slot(deadline, || ticket.given_up())?;
        Ok(Running {
            _slot: slot,
            _turn: turn,
        })
    }

    /// A global slot for work that belongs to no client's sequence (a
    /// simulation, an export), waiting at most `wait`, or until `flag` is raised.
    pub fn slot(self: &Arc<Self>, wait: Duration, flag: &Cancel) -> Result<Slot, Refused> {
        self.wait_for_slot(Instant::now() + wait, || flag.is_cancelled())
    }

    fn wait_for_slot(
        self: &Arc<Self>,
        deadline: Instant,
        given_up: impl Fn() -> bool,
    ) -> Result<Slot, Refused> {
        let mut free = self.slots.lock().unwrap_or_else(|e| e.into_inner());
        while *free == 0 {
            if given_up() {
                return Err(Refused::Superseded);
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(Refused::Busy);
            }
            free = self
                .freed
                .wait_timeout(free, (deadline - now).min(LOOK))
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        *free -= 1;
        Ok(Slot {
            jobs: Arc::clone(self),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_newer_ticket_supersedes_the_older_of_the_same_client_only() {
        let jobs = Arc::new(Jobs::new(2));
        let a1 = jobs.ticket("a", None, Cancel::new());
        let b1 = jobs.ticket("b", None, Cancel::new());
        assert!(!a1.superseded());
        let a2 = jobs.ticket("a", None, Cancel::new());
        assert!(a1.superseded());
        assert!(!a2.superseded());
        assert!(!b1.superseded());
        // The older design's flag is raised (its simulations stop at their next step).
        assert!(a1.flag().is_cancelled());
        assert!(!a2.flag().is_cancelled() && !b1.flag().is_cancelled());
        assert_eq!(
            jobs.run(&a1, Duration::ZERO).err(),
            Some(Refused::Superseded)
        );
    }

    #[test]
    fn an_edit_counted_lower_than_one_seen_is_superseded_on_arrival() {
        let jobs = Arc::new(Jobs::new(2));
        let seventh = jobs.ticket("a", Some(7), Cancel::new());
        let sixth = jobs.ticket("a", Some(6), Cancel::new());
        assert!(sixth.superseded());
        assert!(!seventh.superseded());
        assert_eq!(
            jobs.run(&sixth, Duration::ZERO).err(),
            Some(Refused::Superseded)
        );
        assert!(jobs.run(&seventh, Duration::ZERO).is_ok());
        let eighth = jobs.ticket("a", Some(8), Cancel::new());
        assert!(seventh.superseded() && !eighth.superseded());
    }

    #[test]
    fn a_waiting_design_whose_flag_is_raised_gives_up_at_once() {
        let jobs = Arc::new(Jobs::new(1));
        let (a, b) = (
            jobs.ticket("a", None, Cancel::new()),
            jobs.ticket("b", None, Cancel::new()),
        );
        let _held = jobs.run(&a, Duration::ZERO).ok().unwrap();
        b.flag().cancel();
        let clock = Instant::now();
        assert_eq!(
            jobs.run(&b, Duration::from_secs(60)).err(),
            Some(Refused::Superseded)
        );
        assert!(clock.elapsed() < Duration::from_secs(1));
    }

    #[test]
    fn the_global_cap_holds_and_frees() {
        let jobs = Arc::new(Jobs::new(1));
        let (a, b) = (
            jobs.ticket("a", None, Cancel::new()),
            jobs.ticket("b", None, Cancel::new()),
        );
        let held = jobs.run(&a, Duration::ZERO).ok().unwrap();
        assert_eq!(
            jobs.run(&b, Duration::from_millis(20)).err(),
            Some(Refused::Busy)
        );
        drop(held);
        assert!(jobs.run(&b, Duration::ZERO).is_ok());
    }

    #[test]
    fn a_waiting_design_gives_up_when_superseded_and_runs_when_its_turn_comes() {
        let jobs = &Arc::new(Jobs::new(4));
        let a1 = jobs.ticket("a", None, Cancel::new());
        let held = jobs.run(&a1, Duration::ZERO).ok().unwrap();
        let a2 = jobs.ticket("a", None, Cancel::new());
        let wait = Duration::from_secs(60);
        // Woken by the newer ticket, not by the end of the wait.
        std::thread::scope(|s| {
            let waiting = s.spawn(|| {
                let clock = Instant::now();
                (jobs.run(&a2, wait).err(), clock.elapsed())
            });
            std::thread::sleep(Duration::from_millis(20));
            let a3 = jobs.ticket("a", None, Cancel::new());
            let (why, waited) = waiting.join().unwrap();
            assert_eq!(why, Some(Refused::Superseded));
            assert!(waited < wait / 2, "{waited:?}");
            // Woken by the older design ending.
            let waiting = s.spawn(move || {
                let clock = Instant::now();
                (jobs.run(&a3, wait).is_ok(), clock.elapsed())
            });
            std::thread::sleep(Duration::from_millis(20));
            drop(held);
            let (ran, waited) = waiting.join().unwrap();
            assert!(ran);
            assert!(waited < wait / 2, "{waited:?}");
        });
    }

    #[test]
    fn one_client_runs_one_design_at_a_time() {
        let jobs = Arc::new(Jobs::new(4));
        let a1 = jobs.ticket("a", None, Cancel::new());
        let held = jobs.run(&a1, Duration::ZERO).ok().unwrap();
        let a2 = jobs.ticket("a", None, Cancel::new());
        // a1 is told to stop; a2 waits for it, and gets to run once it has.
        assert!(a1.superseded());
        assert_eq!(
            jobs.run(&a2, Duration::from_millis(20)).err(),
            Some(Refused::Busy)
        );
        drop(held);
        assert!(jobs.run(&a2, Duration::ZERO).is_ok());
    }
}
