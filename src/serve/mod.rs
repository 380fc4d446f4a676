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
mod message;
mod net;
mod state;
mod work;

use std::net::SocketAddr;
use std::sync::Arc;

use crate::error::{Error, Result};
use guard::Guard;
use jobs::Jobs;
pub use net::{CONNECTION_BUFFER, MAX_HEADERS, MAX_HEADER_BYTES};
pub use state::{
    Config, State, BODY_BUDGET, BODY_TIMEOUT, HEADER_TIMEOUT, MAX_BODY_BYTES, MAX_CONNECTIONS,
    MAX_QUEUED, SOLVE_WAIT, WRITE_STALL,
};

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
