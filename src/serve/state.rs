//! How the server runs: its limits, its settings ([`Config`]) and what
//! every request handler shares ([`State`]).

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use super::guard::Guard;
use super::jobs::Jobs;

/// Largest request body accepted, bytes (a bigger one gets 413): 2 MiB, room
/// for a problem with some 50 000 target samples.
pub const MAX_BODY_BYTES: usize = 2 << 20;
/// Request bodies held at once, all requests together, bytes: past it a
/// request gets 503 (32 bodies at the cap).
pub const BODY_BUDGET: usize = 64 << 20;
/// Requests computing or waiting for a solve slot at once; more get 503.
pub const MAX_QUEUED: usize = 64;
/// Connections open at once (fewer if the file descriptor limit, raised to
/// its hard limit at start, leaves less room); past it new connections
/// wait to be accepted.
pub const MAX_CONNECTIONS: usize = 1024;
/// How long a request's head may take to arrive, and how long a kept-alive
/// connection may stay idle between requests.
pub const HEADER_TIMEOUT: Duration = Duration::from_secs(10);
/// How long a request's body may take to arrive (408 after).
pub const BODY_TIMEOUT: Duration = Duration::from_secs(20);
/// How long a response may make no progress (a client that reads nothing)
/// before its connection is dropped.
pub const WRITE_STALL: Duration = Duration::from_secs(20);
/// How long a design or simulation waits for a solve slot before 503.
pub const SOLVE_WAIT: Duration = Duration::from_secs(30);

/// How to run the server.
#[derive(Debug, Clone)]
pub struct Config {
    /// Where to listen (port 0: any free port).
    pub addr: SocketAddr,
    /// Solves (designs, simulations, exports) at once, all clients together.
    pub max_solves: usize,
    /// Threads of each solve's pool.
    pub solve_threads: usize,
    /// The body cap, bytes.
    pub max_body: usize,
    /// How long a solve waits for a slot.
    pub solve_wait: Duration,
    /// Connections open at once.
    pub max_connections: usize,
    /// Time for a request head (and a kept-alive connection's idle wait).
    pub header_timeout: Duration,
    /// Time for a request body.
    pub body_timeout: Duration,
    /// Time a response may make no progress.
    pub write_stall: Duration,
}

impl Config {
    /// Defaults at `addr`: one solve per core, the documented limits.
    pub fn at(addr: SocketAddr) -> Config {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Config {
            addr,
            max_solves: cores,
            solve_threads: cores,
            max_body: MAX_BODY_BYTES,
            solve_wait: SOLVE_WAIT,
            max_connections: MAX_CONNECTIONS,
            header_timeout: HEADER_TIMEOUT,
            body_timeout: BODY_TIMEOUT,
            write_stall: WRITE_STALL,
        }
    }
}

/// What every request handler shares.
pub struct State {
    /// The settings.
    pub config: Config,
    /// Host, Origin and token checks.
    pub guard: Guard,
    /// The solve slots and each client's running design.
    pub jobs: Arc<Jobs>,
    /// The request bodies held at once, bytes ([`BODY_BUDGET`]).
    pub bodies: Arc<tokio::sync::Semaphore>,
    /// Requests computing or waiting for a slot ([`MAX_QUEUED`]).
    pub queued: Arc<tokio::sync::Semaphore>,
}
