//! `kinshape serve`: the designer in the browser.

use std::io::Write;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};

use clap::Args;

use crate::error::{Error, Result};
use crate::serve::{Config, Server, MAX_BODY_BYTES};

const AFTER: &str =
    "Serves the designer page and its JSON API (see the README, \"Designer\"): start from
a shipped problem, drag the target, watch the shape re-design and roll, download DXF, SVG, STL
and the problem JSON (`kinshape design` on it gives the page's shape).

Safe by default: it listens on 127.0.0.1 only; the Host and Origin of every request must be
this server's; the API wants the token in the printed URL (new at every launch); bodies over
2 MiB get 413; at most one running design per browser tab and --max-solves solves at once;
no call reads or writes a file of the machine. Clients that misbehave are cut off: request
heads must arrive within 10 s, bodies within 20 s, a stalled answer is dropped after 20 s, at
most 1024 connections at once (docs/designer-api.md has every limit).

Examples:
  kinshape serve                       # http://127.0.0.1:8150/?token=…
  kinshape serve --port 0 --open       # any free port, and open the browser
  kinshape serve --bind 192.168.1.20   # reachable from the LAN (prints a warning)";

/// Serve the designer in the browser.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for the API and its safety.")]
pub struct ServeArgs {
    /// Port (0: any free port)
    #[arg(long, default_value_t = 8150)]
    port: u16,
    /// Listen on this address instead of 127.0.0.1 (anyone who can reach it and has the token can use the designer)
    #[arg(long, value_name = "ADDR")]
    bind: Option<IpAddr>,
    /// Open the page in the default browser
    #[arg(long)]
    open: bool,
    /// Solves (designs and simulations) at once, all clients together (default: one per core)
    #[arg(long, value_name = "N")]
    max_solves: Option<usize>,
}

pub(crate) fn run(args: ServeArgs) -> Result<()> {
    let ip = args.bind.unwrap_or(IpAddr::V4(Ipv4Addr::LOCALHOST));
    let mut config = Config::at(SocketAddr::new(ip, args.port));
    if let Some(n) = args.max_solves {
        if n == 0 {
            return Err(Error::input("--max-solves", "", "expected at least 1"));
        }
        config.max_solves = n;
    }
    let solves = config.max_solves;
    // Bind first: an address this machine does not have fails before any word of it.
    let server = Server::start(config)?;
    if ip.is_unspecified() {
        eprintln!(
            "warning: listening on every address of this machine; it answers only requests \
             naming it 127.0.0.1, localhost or [::1] (bind one address to be reached by it)"
        );
    } else if !ip.is_loopback() {
        eprintln!(
            "warning: listening on {ip}, not only this machine: anyone who can reach it and \
             has the URL's token can run designs here (the traffic is not encrypted)"
        );
    }
    // Written, not printed: a server whose stdout was closed (`| head -1`)
    // goes on serving rather than dying on the broken pipe.
    let mut out = std::io::stdout();
    let _ = writeln!(out, "kinshape designer: {}", server.url());
    let _ = writeln!(
        out,
        "  listening on {}; {solves} solve(s) at once; bodies up to {} bytes; at most {} \
         connections; Ctrl-C to stop",
        server.addr(),
        MAX_BODY_BYTES,
        server.connections()
    );
    let _ = out.flush();
    if args.open {
        open_browser(&server.url());
    }
    server.wait();
    Ok(())
}

/// Ask the desktop to open `url`; on failure say so (the URL is printed).
fn open_browser(url: &str) {
    let command = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(target_os = "windows") {
        "explorer"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(command).arg(url).spawn() {
        eprintln!("could not open a browser ({command}: {e}); open the URL above");
    }
}
