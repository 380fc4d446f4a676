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
//! a body cap (413), a global cap on concurrent solves, and no call that
//! reads or writes a path of the machine.

pub mod api;
pub mod assets;
pub mod guard;
pub mod http;
pub mod jobs;

use std::net::SocketAddr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crate::error::{Error, Result};
use guard::Guard;
use jobs::Jobs;

/// Largest request body accepted, bytes (a bigger one gets 413): 2 MiB, room
/// for a problem with some 50 000 target samples.
pub const MAX_BODY_BYTES: usize = 2 << 20;
/// Requests answered at once; more get 503 at once.
pub const MAX_HANDLERS: usize = 64;
/// How long a design or simulation waits for a solve slot before 503.
pub const SOLVE_WAIT: Duration = Duration::from_secs(30);

/// How to run the server.
#[derive(Debug, Clone)]
pub struct Config {
    /// Where to listen (port 0: any free port).
    pub addr: SocketAddr,
    /// Solves (designs and simulations) at once, all clients together.
    pub max_solves: usize,
    /// The body cap, bytes.
    pub max_body: usize,
    /// How long a solve waits for a slot.
    pub solve_wait: Duration,
}

impl Config {
    /// Defaults at `addr`: one solve per core, the documented body cap.
    pub fn at(addr: SocketAddr) -> Config {
        Config {
            addr,
            max_solves: std::thread::available_parallelism().map_or(1, |n| n.get()),
            max_body: MAX_BODY_BYTES,
            solve_wait: SOLVE_WAIT,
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
    pub jobs: Jobs,
}

/// A running server.
pub struct Server {
    http: Arc<tiny_http::Server>,
    addr: SocketAddr,
    token: String,
    accept: Option<std::thread::JoinHandle<()>>,
}

impl Server {
    /// Bind and start answering (on a thread of its own).
    pub fn start(config: Config) -> Result<Server> {
        let http = listen(config.addr).map_err(|message| Error::Io {
            path: config.addr.to_string(),
            message: format!("could not listen: {message}"),
        })?;
        let addr = http
            .server_addr()
            .to_ip()
            .ok_or_else(|| Error::Numerical("the server has no IP address".into()))?;
        let token = guard::new_token().map_err(|e| Error::Io {
            path: "the operating system's random source".into(),
            message: e.to_string(),
        })?;
        let state = Arc::new(State {
            guard: Guard::new(addr, token.clone()),
            jobs: Jobs::new(config.max_solves),
            config,
        });
        let http = Arc::new(http);
        let accept = {
            let http = Arc::clone(&http);
            std::thread::spawn(move || accept_loop(&http, state))
        };
        Ok(Server {
            http,
            addr,
            token,
            accept: Some(accept),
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
        if let Some(accept) = self.accept.take() {
            let _ = accept.join();
        }
    }
}

impl Drop for Server {
    /// Stop accepting (requests being answered finish on their threads).
    fn drop(&mut self) {
        self.http.unblock();
        if let Some(accept) = self.accept.take() {
            let _ = accept.join();
        }
    }
}

/// A listener whose connections send at once: tiny_http writes through a
/// 1 KiB buffer, and with Nagle's algorithm each piece after the first of a
/// response (or each event of a stream) would wait for the client's delayed
/// ACK, ~40 ms. Accepted sockets inherit TCP_NODELAY from the listener.
fn listen(addr: SocketAddr) -> std::result::Result<tiny_http::Server, String> {
    let listener = std::net::TcpListener::bind(addr).map_err(|e| e.to_string())?;
    socket2::SockRef::from(&listener)
        .set_tcp_nodelay(true)
        .map_err(|e| e.to_string())?;
    tiny_http::Server::from_listener(listener, None).map_err(|e| e.to_string())
}

/// Hand each request to a thread of its own, at most [`MAX_HANDLERS`] at once.
fn accept_loop(http: &tiny_http::Server, state: Arc<State>) {
    let active = Arc::new(AtomicUsize::new(0));
    for request in http.incoming_requests() {
        if active.fetch_add(1, Ordering::SeqCst) >= MAX_HANDLERS {
            active.fetch_sub(1, Ordering::SeqCst);
            let _ = request.respond(http::json_reply(
                503,
                &serde_json::json!({"error": "too many requests at once"}),
            ));
            continue;
        }
        let (state, done) = (Arc::clone(&state), Arc::clone(&active));
        let spawned = std::thread::Builder::new()
            .name("kinshape-serve".into())
            .spawn(move || {
                http::handle(request, &state);
                done.fetch_sub(1, Ordering::SeqCst);
            });
        if spawned.is_err() {
            // No thread to be had: the request is dropped (its connection closes).
            active.fetch_sub(1, Ordering::SeqCst);
        }
    }
}
