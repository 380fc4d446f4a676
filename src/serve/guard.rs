//! Who may talk to the server: the Host a request names must be this
//! server's own (a DNS-rebound name is refused), a browser's Origin must be
//! this server's page (a page of another site cannot drive the API), and the
//! API wants the token printed with the URL, fresh at every launch.

use std::net::SocketAddr;

/// Why a request is refused before it is read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Denied {
    /// 403: the Host header is not this server's address.
    Host(String),
    /// 403: the Origin header is another site's.
    Origin(String),
    /// 401: the API token is missing or wrong.
    Token,
}

impl Denied {
    /// The HTTP status.
    pub fn status(&self) -> u16 {
        match self {
            Denied::Host(_) | Denied::Origin(_) => 403,
            Denied::Token => 401,
        }
    }

    /// What was wrong, in words.
    pub fn message(&self) -> String {
        match self {
            Denied::Host(h) => format!(
                "Host '{h}' is not this server's address: open the URL kinshape serve printed"
            ),
            Denied::Origin(o) => {
                format!(
                    "Origin '{o}' is not this server's page: requests from other sites are refused"
                )
            }
            Denied::Token => {
                "expected this launch's token (the token= part of the URL kinshape serve printed) \
                 in the X-Kinshape-Token header or the token query parameter"
                    .into()
            }
        }
    }
}

/// The names this server answers to and the token its API wants.
#[derive(Debug, Clone)]
pub struct Guard {
    hosts: Vec<String>,
    token: String,
}

/// A fresh random token: 128 bits from the operating system, in hex.
pub fn new_token() -> std::io::Result<String> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| std::io::Error::other(e.to_string()))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

impl Guard {
    /// For a server listening on `addr`: on loopback it answers to
    /// 127.0.0.1, localhost and `[::1]` at its port; on another address, to
    /// that address too.
    pub fn new(addr: SocketAddr, token: String) -> Guard {
        let port = addr.port();
        let mut hosts = vec![
            format!("127.0.0.1:{port}"),
            format!("localhost:{port}"),
            format!("[::1]:{port}"),
        ];
        if !addr.ip().is_loopback() && !addr.ip().is_unspecified() {
            hosts.push(addr.to_string());
        }
        Guard { hosts, token }
    }

    /// The token.
    pub fn token(&self) -> &str {
        &self.token
    }

    /// Check Host and Origin (every request).
    pub fn check_site(&self, host: Option<&str>, origin: Option<&str>) -> Result<(), Denied> {
        let host = host.unwrap_or("");
        if !self.hosts.iter().any(|h| h.eq_ignore_ascii_case(host)) {
            return Err(Denied::Host(host.to_string()));
        }
        if let Some(origin) = origin {
            let ok = origin
                .strip_prefix("http://")
                .is_some_and(|o| self.hosts.iter().any(|h| h.eq_ignore_ascii_case(o)));
            if !ok {
                return Err(Denied::Origin(origin.to_string()));
            }
        }
        Ok(())
    }

    /// Check the API token (every API request), in constant time.
    pub fn check_token(&self, given: Option<&str>) -> Result<(), Denied> {
        let given = given.unwrap_or("").as_bytes();
        let want = self.token.as_bytes();
        let differ = given.len() != want.len()
            || given
                .iter()
                .zip(want)
                .fold(0u8, |acc, (a, b)| acc | (a ^ b))
                != 0;
        if differ {
            Err(Denied::Token)
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guard() -> Guard {
        Guard::new("127.0.0.1:8150".parse().unwrap(), "abc123".into())
    }

    #[test]
    fn own_names_pass_and_others_are_refused() {
        let g = guard();
        assert!(g.check_site(Some("127.0.0.1:8150"), None).is_ok());
        assert!(g
            .check_site(Some("localhost:8150"), Some("http://localhost:8150"))
            .is_ok());
        assert_eq!(
            g.check_site(Some("evil.example:8150"), None),
            Err(Denied::Host("evil.example:8150".into()))
        );
        assert!(g.check_site(None, None).is_err());
        assert!(g
            .check_site(Some("127.0.0.1:8150"), Some("http://evil.example"))
            .is_err());
        assert!(g.check_site(Some("127.0.0.1:8150"), Some("null")).is_err());
        assert!(g
            .check_site(Some("127.0.0.1:8150"), Some("https://127.0.0.1:8150"))
            .is_err());
    }

    #[test]
    fn the_token_must_match_exactly() {
        let g = guard();
        assert!(g.check_token(Some("abc123")).is_ok());
        assert_eq!(g.check_token(Some("abc124")), Err(Denied::Token));
        assert_eq!(g.check_token(Some("abc12")), Err(Denied::Token));
        assert_eq!(g.check_token(None), Err(Denied::Token));
    }

    #[test]
    fn tokens_are_fresh() {
        let (a, b) = (new_token().unwrap(), new_token().unwrap());
        assert_eq!(a.len(), 32);
        assert_ne!(a, b);
    }
}
