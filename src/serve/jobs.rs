//! Who may solve now: one running design per client (a newer design from
//! the same client cancels the older one) and a global cap on concurrent
//! solves, so a busy page cannot take the machine.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Clients remembered at most; past this, idle ones are forgotten.
const MAX_CLIENTS: usize = 256;

/// One client's designs: the newest generation asked for, whether one is
/// running, and a signal when that one ends or a newer one is asked for
/// (so a waiting design starts, or gives up, at once rather than at a poll).
#[derive(Default)]
struct Client {
    latest: AtomicU64,
    running: Mutex<bool>,
    changed: Condvar,
}

impl Client {
    fn running(&self) -> MutexGuard<'_, bool> {
        self.running.lock().unwrap_or_else(|e| e.into_inner())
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

/// A design's place: whether a newer one from its client has superseded it.
pub struct Ticket {
    client: Arc<Client>,
    generation: u64,
}

impl Ticket {
    /// A newer design from the same client was asked for.
    pub fn superseded(&self) -> bool {
        self.client.latest.load(Ordering::SeqCst) != self.generation
    }
}

/// One global solve slot, held while a solve runs.
pub struct Slot<'a> {
    jobs: &'a Jobs,
}

/// Held while a design runs: its client's turn and one global slot.
pub struct Running<'a> {
    _slot: Slot<'a>,
    _turn: Turn<'a>,
}

/// A client's turn to run its design; ending it wakes the next one waiting.
struct Turn<'a> {
    client: &'a Client,
}

impl Drop for Turn<'_> {
    fn drop(&mut self) {
        *self.client.running() = false;
        self.client.changed.notify_all();
    }
}

impl Drop for Slot<'_> {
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

    /// A new design from `client`: every older one of it is superseded.
    /// Older is by `edit`, the client's own count of its edits, when it
    /// gives one (its requests, on connections of their own, may arrive in
    /// another order than they were sent: an edit counted lower than one
    /// already seen is superseded at once); otherwise by arrival.
    pub fn ticket(&self, client: &str, edit: Option<u64>) -> Ticket {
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
        // Older designs waiting for their turn give up now (the running one
        // sees it at its next iteration).
        drop(entry.running());
        entry.changed.notify_all();
        drop(self.slots.lock().unwrap_or_else(|e| e.into_inner()));
        self.freed.notify_all();
        Ticket {
            client: entry,
            generation,
        }
    }

    /// Wait (at most `wait`) until this client's older design has stopped
    /// and a global slot is free; give up as soon as the ticket is superseded.
    pub fn run<'a>(&'a self, ticket: &'a Ticket, wait: Duration) -> Result<Running<'a>, Refused> {
        let deadline = Instant::now() + wait;
        let client = &*ticket.client;
        let mut running = client.running();
        while *running {
            if ticket.superseded() {
                return Err(Refused::Superseded);
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(Refused::Busy);
            }
            running = client
                .changed
                .wait_timeout(running, deadline - now)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        if ticket.superseded() {
            return Err(Refused::Superseded);
        }
        *running = true;
        drop(running);
        let turn = Turn { client };
        let slot = self.wait_for_slot(deadline, || ticket.superseded())?;
        Ok(Running {
            _slot: slot,
            _turn: turn,
        })
    }

    /// A global slot for a solve that belongs to no client's sequence (a
    /// simulation), waiting at most `wait`.
    pub fn slot(&self, wait: Duration) -> Result<Slot<'_>, Refused> {
        self.wait_for_slot(Instant::now() + wait, || false)
    }

    fn wait_for_slot(
        &self,
        deadline: Instant,
        superseded: impl Fn() -> bool,
    ) -> Result<Slot<'_>, Refused> {
        let mut free = self.slots.lock().unwrap_or_else(|e| e.into_inner());
        while *free == 0 {
            if superseded() {
                return Err(Refused::Superseded);
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(Refused::Busy);
            }
            let left = (deadline - now).min(Duration::from_millis(50));
            free = self
                .freed
                .wait_timeout(free, left)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        *free -= 1;
        Ok(Slot { jobs: self })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_newer_ticket_supersedes_the_older_of_the_same_client_only() {
        let jobs = Jobs::new(2);
        let a1 = jobs.ticket("a", None);
        let b1 = jobs.ticket("b", None);
        assert!(!a1.superseded());
        let a2 = jobs.ticket("a", None);
        assert!(a1.superseded());
        assert!(!a2.superseded());
        assert!(!b1.superseded());
        assert_eq!(
            jobs.run(&a1, Duration::ZERO).err(),
            Some(Refused::Superseded)
        );
    }

    #[test]
    fn an_edit_counted_lower_than_one_seen_is_superseded_on_arrival() {
        let jobs = Jobs::new(2);
        let seventh = jobs.ticket("a", Some(7));
        let sixth = jobs.ticket("a", Some(6));
        assert!(sixth.superseded());
        assert!(!seventh.superseded());
        assert_eq!(
            jobs.run(&sixth, Duration::ZERO).err(),
            Some(Refused::Superseded)
        );
        assert!(jobs.run(&seventh, Duration::ZERO).is_ok());
        let eighth = jobs.ticket("a", Some(8));
        assert!(seventh.superseded() && !eighth.superseded());
    }

    #[test]
    fn the_global_cap_holds_and_frees() {
        let jobs = Jobs::new(1);
        let (a, b) = (jobs.ticket("a", None), jobs.ticket("b", None));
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
        let jobs = &Jobs::new(4);
        let a1 = jobs.ticket("a", None);
        let held = jobs.run(&a1, Duration::ZERO).ok().unwrap();
        let a2 = jobs.ticket("a", None);
        let wait = Duration::from_secs(60);
        // Woken by the newer ticket, not by the end of the wait.
        std::thread::scope(|s| {
            let waiting = s.spawn(|| {
                let clock = Instant::now();
                (jobs.run(&a2, wait).err(), clock.elapsed())
            });
            std::thread::sleep(Duration::from_millis(20));
            let a3 = jobs.ticket("a", None);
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
        let jobs = Jobs::new(4);
        let a1 = jobs.ticket("a", None);
        let held = jobs.run(&a1, Duration::ZERO).ok().unwrap();
        let a2 = jobs.ticket("a", None);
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
