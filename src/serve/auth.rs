//! Who may do what. Without a token file the service is read-only for everyone (and may only
//! listen on loopback); with one, a request that changes anything carries a token — as
//! `Authorization: Bearer TOKEN` (the API) or as the session cookie a page login set, with the
//! form's CSRF field and a same-origin `Origin` (the pages).
//!
//! Tokens are stored as argon2 hashes (`brittle token FILE` makes one, prints it once and
//! appends its hash). Checking a token against argon2 costs tens of milliseconds by design, so a
//! token that passed once is remembered by its SHA-256 for the server's life; a wrong one pays
//! the full price every time.

use argon2::password_hash::{PasswordHash, PasswordHasher, PasswordVerifier, SaltString};
use argon2::Argon2;
use sha2::{Digest, Sha256};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use std::sync::Mutex;

/// Random bytes in a token, a session id and a CSRF value.
const SECRET_BYTES: usize = 32;

/// The session cookie's name.
pub const COOKIE: &str = "brittle_session";

/// Hex of `n` random bytes from the operating system.
pub fn random_hex(n: usize) -> Result<String, String> {
    let mut b = vec![0u8; n];
    getrandom::fill(&mut b).map_err(|e| format!("no randomness from the operating system: {e}"))?;
    Ok(b.iter().map(|x| format!("{x:02x}")).collect())
}

fn sha(s: &str) -> [u8; 32] {
    Sha256::digest(s.as_bytes()).into()
}

/// A new token and its argon2 hash (PHC string).
pub fn new_token() -> Result<(String, String), String> {
    let token = random_hex(SECRET_BYTES)?;
    let mut salt = [0u8; 16];
    getrandom::fill(&mut salt).map_err(|e| e.to_string())?;
    let salt = SaltString::encode_b64(&salt).map_err(|e| e.to_string())?;
    let hash = Argon2::default().hash_password(token.as_bytes(), &salt).map_err(|e| e.to_string())?.to_string();
    Ok((token, hash))
}

/// The hashes a token file holds, checked line by line.
pub fn read_token_file(path: &Path) -> Result<Vec<String>, String> {
    let p = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{p}: cannot read the token file: {e}"))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        PasswordHash::new(l).map_err(|e| format!("{p}: line {}: not an argon2 hash ({e}); make tokens with `brittle token {p}`", k + 1))?;
        out.push(l.to_string());
    }
    if out.is_empty() {
        return Err(format!("{p}: no token hash in it; make one with `brittle token {p}`"));
    }
    Ok(out)
}

/// A logged-in page session.
#[derive(Clone)]
pub struct Session {
    pub csrf: String,
}

/// The tokens and the page sessions.
pub struct Auth {
    hashes: Vec<String>,
    known_good: Mutex<HashSet<[u8; 32]>>,
    sessions: Mutex<HashMap<String, Session>>,
}

impl Auth {
    pub fn new(hashes: Vec<String>) -> Auth {
        Auth { hashes, known_good: Mutex::new(HashSet::new()), sessions: Mutex::new(HashMap::new()) }
    }

    /// Whether anyone may write (a token file was given).
    pub fn writable(&self) -> bool {
        !self.hashes.is_empty()
    }

    /// Whether `token` is one of the file's.
    pub fn check_token(&self, token: &str) -> bool {
        if token.is_empty() || self.hashes.is_empty() {
            return false;
        }
        let key = sha(token);
        if self.known_good.lock().unwrap_or_else(|e| e.into_inner()).contains(&key) {
            return true;
        }
        let ok = self.hashes.iter().any(|h| PasswordHash::new(h).is_ok_and(|ph| Argon2::default().verify_password(token.as_bytes(), &ph).is_ok()));
        if ok {
            self.known_good.lock().unwrap_or_else(|e| e.into_inner()).insert(key);
        }
        ok
    }

    /// A new session for a good token: its id (the cookie) and its CSRF value.
    pub fn login(&self, token: &str) -> Option<(String, Session)> {
        if !self.check_token(token) {
            return None;
        }
        let id = random_hex(SECRET_BYTES).ok()?;
        let s = Session { csrf: random_hex(SECRET_BYTES).ok()? };
        self.sessions.lock().unwrap_or_else(|e| e.into_inner()).insert(id.clone(), s.clone());
        Some((id, s))
    }

    pub fn logout(&self, id: &str) {
        self.sessions.lock().unwrap_or_else(|e| e.into_inner()).remove(id);
    }

    pub fn session(&self, id: &str) -> Option<Session> {
        self.sessions.lock().unwrap_or_else(|e| e.into_inner()).get(id).cloned()
    }
}

/// The session cookie's value in a `Cookie` header.
pub fn cookie_of(header: Option<&str>) -> Option<String> {
    header?.split(';').map(str::trim).find_map(|kv| kv.strip_prefix(COOKIE).and_then(|r| r.strip_prefix('=')).map(str::to_string))
}

/// Constant-time equality of two strings (CSRF values).
pub fn same_secret(a: &str, b: &str) -> bool {
    sha(a) == sha(b)
}
