//! Who may solve now: one running design per client (a newer design from
//! the same client cancels the older one) and a global cap on concurrent
//! solves, so a busy page cannot take the machine.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Clients remembered at most; past this, idle ones are forgotten.
const MAX_CLIENTS: usize = 256;

/// One client's designs: the newest generation asked for, and a lock held
/// by the one that is running.
#[derive(Default)]
struct Client {
    latest: AtomicU64,
    running: Mutex<()>,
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

/// Held while a design runs: its client's lock and one global slot.
pub struct Running<'a> {
    _slot: Slot<'a>,
    _client: MutexGuard<'a, ()>,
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
    pub fn ticket(&self, client: &str) -> Ticket {
        let mut clients = self.clients.lock().unwrap_or_else(|e| e.into_inner());
        if clients.len() >= MAX_CLIENTS && !clients.contains_key(client) {
            clients.retain(|_, c| Arc::strong_count(c) > 1);
        }
        let entry = clients.entry(client.to_string()).or_default().clone();
        let generation = entry.latest.fetch_add(1, Ordering::SeqCst) + 1;
        Ticket {
            client: entry,
            generation,
        }
    }

    /// Wait (at most `wait`) until this client's older design has stopped
    /// and a global slot is free; give up as soon as the ticket is superseded.
    pub fn run<'a>(&'a self, ticket: &'a Ticket, wait: Duration) -> Result<Running<'a>, Refused> {
        let deadline = Instant::now() + wait;
        let poll = Duration::from_millis(5);
        let client = loop {
            if ticket.superseded() {
                return Err(Refused::Superseded);
            }
            match ticket.client.running.try_lock() {
                Ok(guard) => break guard,
                Err(std::sync::TryLockError::Poisoned(p)) => break p.into_inner(),
                Err(std::sync::TryLockError::WouldBlock) if Instant::now() >= deadline => {
                    return Err(Refused::Busy)
                }
                Err(std::sync::TryLockError::WouldBlock) => std::thread::sleep(poll),
            }
        };
        let slot = self.wait_for_slot(deadline, || ticket.superseded())?;
        Ok(Running {
            _slot: slot,
            _client: client,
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
        let a1 = jobs.ticket("a");
        let b1 = jobs.ticket("b");
        assert!(!a1.superseded());
        let a2 = jobs.ticket("a");
        assert!(a1.superseded());
        assert!(!a2.superseded());
        assert!(!b1.superseded());
        assert_eq!(
            jobs.run(&a1, Duration::ZERO).err(),
            Some(Refused::Superseded)
        );
    }

    #[test]
    fn the_global_cap_holds_and_frees() {
        let jobs = Jobs::new(1);
        let (a, b) = (jobs.ticket("a"), jobs.ticket("b"));
        let held = jobs.run(&a, Duration::ZERO).ok().unwrap();
        assert_eq!(
            jobs.run(&b, Duration::from_millis(20)).err(),
            Some(Refused::Busy)
        );
        drop(held);
        assert!(jobs.run(&b, Duration::ZERO).is_ok());
    }

    #[test]
    fn one_client_runs_one_design_at_a_time() {
        let jobs = Jobs::new(4);
        let a1 = jobs.ticket("a");
        let held = jobs.run(&a1, Duration::ZERO).ok().unwrap();
        let a2 = jobs.ticket("a");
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
