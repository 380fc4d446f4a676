//! The connections: a tokio runtime that accepts at most
//! [`Limits::connections`] at once (a semaphore in the accept loop; past it
//! new connections wait in the kernel's queue) and runs each through
//! hyper's HTTP/1.1 with its limits: a whole request head in
//! [`Limits::header_timeout`] (which also closes a kept-alive connection
//! idle that long), a head of at most [`MAX_HEADER_BYTES`] and
//! [`MAX_HEADERS`] lines (431), a read buffer of at most
//! [`CONNECTION_BUFFER`], and a write that makes no progress for
//! [`Limits::write_stall`] drops the connection (a client that stops
//! reading its answer lets go of its solve slot then).

use std::future::Future;
use std::io;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;

use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Semaphore;
use tokio::time::Sleep;

use super::state::State;

/// Largest request head (request line and headers), bytes: larger gets 431.
pub const MAX_HEADER_BYTES: usize = 16 << 10;
/// Most header lines in a request: more gets 431.
pub const MAX_HEADERS: usize = 64;
/// A connection's read buffer at most, bytes (hyper's `max_buf_size`).
pub const CONNECTION_BUFFER: usize = 32 << 10;
/// File descriptors kept free of connections (the listener, the runtime,
/// files the process has open).
const RESERVED_FDS: u64 = 64;

/// The limits of the connections.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Connections open at once.
    pub connections: usize,
    /// Time for a request's head to arrive, and for a kept-alive
    /// connection to start its next request.
    pub header_timeout: Duration,
    /// Time a write may make no progress before the connection is dropped.
    pub write_stall: Duration,
}

/// Bind `addr` (before anything is printed or started: a bad address fails here).
pub fn bind(addr: SocketAddr) -> io::Result<std::net::TcpListener> {
    let listener = std::net::TcpListener::bind(addr)?;
    listener.set_nonblocking(true)?;
    Ok(listener)
}

/// The connections the file descriptor limit leaves room for, at most
/// `wanted`: the soft limit is first raised to the hard one.
pub fn connection_cap(wanted: usize) -> usize {
    let limit = raise_fd_limit();
    let room = limit.saturating_sub(RESERVED_FDS).max(16);
    wanted
        .min(usize::try_from(room).unwrap_or(usize::MAX))
        .max(1)
}

#[cfg(unix)]
fn raise_fd_limit() -> u64 {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit and setrlimit read and write the struct given, nothing else.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) != 0 {
            return 1024;
        }
        if limit.rlim_cur < limit.rlim_max {
            let raised = libc::rlimit {
                rlim_cur: limit.rlim_max,
                rlim_max: limit.rlim_max,
            };
            if libc::setrlimit(libc::RLIMIT_NOFILE, &raised) == 0 {
                limit = raised;
            }
        }
    }
    // rlim_t is u64 on Linux and macOS, not on every unix.
    #[allow(clippy::unnecessary_cast)]
    let current = limit.rlim_cur as u64;
    current
}

#[cfg(not(unix))]
fn raise_fd_limit() -> u64 {
    // Windows has no descriptor limit of this kind; sockets are handles.
    u64::MAX
}

/// Accept connections, each on a task of its own, until the runtime ends.
pub async fn accept_loop(listener: std::net::TcpListener, state: Arc<State>, limits: Limits) {
    let Ok(listener) = TcpListener::from_std(listener) else {
        return;
    };
    let open = Arc::new(Semaphore::new(limits.connections));
    loop {
        let Ok(permit) = Arc::clone(&open).acquire_owned().await else {
            return;
        };
        match listener.accept().await {
            Ok((stream, _)) => {
                let state = Arc::clone(&state);
                tokio::spawn(async move {
                    serve(stream, state, limits).await;
                    drop(permit);
                });
            }
            // Out of descriptors or memory for a moment, or a connection
            // reset before it was accepted: never a reason to stop serving.
            Err(_) => tokio::time::sleep(Duration::from_millis(50)).await,
        }
    }
}

/// One connection through hyper, with the limits.
async fn serve(stream: TcpStream, state: Arc<State>, limits: Limits) {
    // Each event of a stream goes out at once (no wait for a delayed ACK).
    let _ = stream.set_nodelay(true);
    let io = TokioIo::new(Guarded::new(stream, limits.write_stall));
    let service = hyper::service::service_fn(move |request| {
        let state = Arc::clone(&state);
        async move { Ok::<_, std::convert::Infallible>(super::http::handle(request, state).await) }
    });
    let mut http = http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout)
        .max_buf_size(CONNECTION_BUFFER)
        .max_header_size(MAX_HEADER_BYTES)
        .max_headers(MAX_HEADERS)
        .keep_alive(true);
    // A connection's errors (a reset, a timeout, a malformed request that
    // hyper answered itself) end that connection only.
    let _ = http.serve_connection(io, service).await;
}

/// A socket whose writes fail once they have made no progress for `stall`.
struct Guarded {
    stream: TcpStream,
    stall: Duration,
    stalled: Option<Pin<Box<Sleep>>>,
}

impl Guarded {
    fn new(stream: TcpStream, stall: Duration) -> Guarded {
        Guarded {
            stream,
            stall,
            stalled: None,
        }
    }

    /// A write's result, with the stall clock started, kept or stopped.
    fn watch<T>(
        &mut self,
        cx: &mut Context<'_>,
        polled: Poll<io::Result<T>>,
    ) -> Poll<io::Result<T>> {
        if polled.is_ready() {
            self.stalled = None;
            return polled;
        }
        let stall = self.stall;
        let clock = self
            .stalled
            .get_or_insert_with(|| Box::pin(tokio::time::sleep(stall)));
        match clock.as_mut().poll(cx) {
            Poll::Ready(()) => Poll::Ready(Err(io::Error::new(
                io::ErrorKind::TimedOut,
                "the client read nothing of its answer for too long",
            ))),
            Poll::Pending => Poll::Pending,
        }
    }
}

impl AsyncRead for Guarded {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_read(cx, buf)
    }
}

impl AsyncWrite for Guarded {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let polled = Pin::new(&mut self.stream).poll_write(cx, buf);
        self.watch(cx, polled)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let polled = Pin::new(&mut self.stream).poll_write_vectored(cx, bufs);
        self.watch(cx, polled)
    }

    fn is_write_vectored(&self) -> bool {
        self.stream.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let polled = Pin::new(&mut self.stream).poll_flush(cx);
        self.watch(cx, polled)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let polled = Pin::new(&mut self.stream).poll_shutdown(cx);
        self.watch(cx, polled)
    }
}
