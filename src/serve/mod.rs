//! `kinshape serve`: the designer in the browser. A local HTTP server that
//! serves one page (shipped inside the binary) and a JSON API over the
//! library's own pipeline:
//!
//! - `POST /api/design`: a problem in the problem file schema → the
//!   summary (as summary.json), the shape (as shape.json) and the series
//!   the page plots; with `Accept: text/event-stream` the iterations stream
//!   first. A newer design from the same client (`X-Kinshape-Client`)
//!   cancels the running one.
//! - `POST /api/simulate`: a problem → its run (as `kinshape simulate`).
//! - `POST /api/export`: a shape definition and a format → DXF, SVG, STL or
//!   CSV bytes (the writers of `kinshape export`).
//!
//! Safe by default: loopback only unless told otherwise, Host and Origin
//! checked on every request, a fresh token per launch required by the API,
//! and no call that reads or writes a path of the machine. Hardened against
//! clients that misbehave, with or without the token (hyper's HTTP/1.1 on
//! tokio; the limits are in docs/designer-api.md): a connection cap, a
//! time limit on every request head, body and stalled write, a head size
//! cap, a body cap (413) checked before any byte of the body is read, a
//! budget for the bodies held at once, a cap on the requests computing or
//! waiting at once, a global cap on concurrent solves, a bound on the
//! problem a design or simulation may pose, and every solve stopped within
//! a step when nobody waits for it any more (`crate::cancel`).

pub mod api;
pub mod assets;
mod body;
pub mod guard;
pub mod http;
pub mod jobs;
mod net;
mod work;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use crate::error::{Error, Result};
use guard::Guard;
use jobs::Jobs;
pub use net::{CONNECTION_BUFFER, MAX_HEADERS, MAX_HEADER_BYTES};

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

/// A running server.
pub struct Server {
    runtime: Option<tokio::runtime::Runtime>,
    accept: Option<tokio::task::JoinHandle<()>>,
    addr: SocketAddr,
    token: String,
    connections: usize,
}

impl Server {
    /// Bind and start answering (on threads of its own). Binding comes
    /// first: an address this machine does not have fails here.
    pub fn start(config: Config) -> Result<Server> {
        let could_not = |message: String| Error::Io {
            path: config.addr.to_string(),
            message: format!("could not listen: {message}"),
        };
        let listener = net::bind(config.addr).map_err(|e| could_not(e.to_string()))?;
        let addr = listener
            .local_addr()
            .map_err(|e| could_not(e.to_string()))?;
        let token = guard::new_token().map_err(|e| Error::Io {
            path: "the operating system's random source".into(),
            message: e.to_string(),
        })?;
        let limits = net::Limits {
            connections: net::connection_cap(config.max_connections),
            header_timeout: config.header_timeout,
            write_stall: config.write_stall,
        };
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .max_blocking_threads(MAX_QUEUED + 8)
            .thread_name("kinshape-serve")
            .enable_io()
            .enable_time()
            .build()
            .map_err(|e| could_not(e.to_string()))?;
        let state = Arc::new(State {
            guard: Guard::new(addr, token.clone()),
            jobs: Arc::new(Jobs::new(config.max_solves)),
            bodies: Arc::new(tokio::sync::Semaphore::new(BODY_BUDGET)),
            queued: Arc::new(tokio::sync::Semaphore::new(MAX_QUEUED)),
            config,
        });
        let accept = {
            let _inside = runtime.enter();
            runtime.spawn(net::accept_loop(listener, state, limits))
        };
        Ok(Server {
            runtime: Some(runtime),
            accept: Some(accept),
            addr,
            token,
            connections: limits.connections,
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// This launch's API token.
    pub fn token(&self) -> &str {
        &self.token
    }

    /// Connections it accepts at once (the cap, within the descriptor limit).
    pub fn connections(&self) -> usize {
        self.connections
    }

    /// The page's URL, token included.
    pub fn url(&self) -> String {
        let host = if self.addr.ip().is_unspecified() {
            format!("127.0.0.1:{}", self.addr.port())
        } else {
            self.addr.to_string()
        };
        format!("http://{host}/?token={}", self.token)
    }

    /// Answer requests until the process ends.
    pub fn wait(mut self) {
        if let (Some(runtime), Some(accept)) = (self.runtime.as_ref(), self.accept.take()) {
            let _ = runtime.block_on(accept);
        }
    }
}

impl Drop for Server {
    /// Stop accepting and drop every connection (a solve whose request is
    /// dropped stops at its next step).
    fn drop(&mut self) {
        if let Some(runtime) = self.runtime.take() {
            runtime.shutdown_background();
        }
    }
}
