//! One writer per shard of a campaign directory: `lock-<i>-of-<n>.json` holds the writer's pid,
//! host and start time, and is refreshed (heartbeat) while it works.
//!
//! A second run on the same shard refuses at once, naming the writer. A lock is stale — and is
//! taken over with a message — when its process no longer exists on this host, or, for a lock
//! written on another host, when its heartbeat is older than [`STALE_AFTER_S`] (the host is gone
//! or the process died there). The lock file is created exclusively, so two runs starting
//! together cannot both take it.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

use crate::shared::civil::{rfc3339, unix_now};
use crate::shared::os::{host_name, process_alive};

/// A lock whose heartbeat is older than this (s) is stale when its host is another one.
pub const STALE_AFTER_S: i64 = 300;
/// How often the holder refreshes the lock (s).
pub const HEARTBEAT_S: u64 = 30;

/// What a lock file records.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Holder {
    pid: u32,
    host: String,
    /// Start of the run (s since the Unix epoch).
    since: i64,
    /// Last heartbeat (s since the Unix epoch).
    beat: i64,
}

/// A held lock; released (the file removed) when dropped.
pub struct Lock {
    path: PathBuf,
    holder: Holder,
    last_beat: Instant,
}

impl Lock {
    /// Takes the lock `dir/lock-<name>.json` for this process, or refuses naming its holder.
    pub fn acquire(dir: &Path, name: &str) -> Result<Lock> {
        crate::shared::fsio::create_dir_all(dir)?;
        let path = dir.join(format!("lock-{name}.json"));
        let now = unix_now();
        let holder = Holder {
            pid: std::process::id(),
            host: host_name(),
            since: now,
            beat: now,
        };
        for _attempt in 0..3 {
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    f.write_all(serde_json::to_string(&holder)?.as_bytes())
                        .and_then(|_| f.sync_all())
                        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
                    return Ok(Lock {
                        path,
                        holder,
                        last_beat: Instant::now(),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    match serde_json::from_str::<Holder>(&text) {
                        Ok(h) if !stale(&h, &holder.host, now) => bail!(
                            "campaign in {} is being written by pid {} on {} since {} (last sign of life {}): wait for it to finish, or stop it first; if that process is gone, remove {}",
                            dir.display(),
                            h.pid,
                            h.host,
                            rfc3339(h.since),
                            rfc3339(h.beat),
                            path.display()
                        ),
                        Ok(h) => eprintln!(
                            "wvb: taking over the stale lock of pid {} on {} (since {}, last sign of life {}): {}",
                            h.pid,
                            h.host,
                            rfc3339(h.since),
                            rfc3339(h.beat),
                            if h.host == holder.host {
                                "the process no longer exists"
                            } else {
                                "no heartbeat for longer than the stale limit"
                            }
                        ),
                        // half-written by a process killed while creating it
                        Err(_) => eprintln!(
                            "wvb: taking over the unreadable lock {}",
                            path.display()
                        ),
                    }
                    std::fs::remove_file(&path).ok();
                }
                Err(e) => bail!("cannot create the lock {}: {e}", path.display()),
            }
        }
        bail!(
            "cannot take the lock {}: another run keeps creating it",
            path.display()
        )
    }

    /// Refreshes the heartbeat when [`HEARTBEAT_S`] have passed (cheap to call often).
    pub fn heartbeat(&mut self) {
        if self.last_beat.elapsed() < Duration::from_secs(HEARTBEAT_S) {
            return;
        }
        self.last_beat = Instant::now();
        self.holder.beat = unix_now();
        if let Ok(text) = serde_json::to_string(&self.holder) {
            crate::shared::fsio::write_atomic(&self.path, text.as_bytes()).ok();
        }
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        std::fs::remove_file(&self.path).ok();
    }
}

fn stale(h: &Holder, this_host: &str, now: i64) -> bool {
    if h.host == this_host {
        !process_alive(h.pid) || h.pid == std::process::id()
    } else {
        now - h.beat > STALE_AFTER_S
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_lock_refused_stale_taken_over() {
        let d = tempfile::tempdir().unwrap();
        let a = Lock::acquire(d.path(), "0-of-1").unwrap();
        // a live holder (this process as another pid cannot be faked: write its record by hand)
        drop(a);
        let path = d.path().join("lock-0-of-1.json");
        let live = Holder {
            pid: 1, // init: always alive
            host: host_name(),
            since: unix_now(),
            beat: unix_now(),
        };
        std::fs::write(&path, serde_json::to_string(&live).unwrap()).unwrap();
        let e = Lock::acquire(d.path(), "0-of-1").err().unwrap().to_string();
        assert!(e.contains("being written by pid 1"), "{e}");
        // a dead pid on this host is stale
        let dead = Holder {
            pid: u32::MAX / 2,
            ..live.clone()
        };
        std::fs::write(&path, serde_json::to_string(&dead).unwrap()).unwrap();
        let l = Lock::acquire(d.path(), "0-of-1").unwrap();
        drop(l);
        assert!(!path.exists());
        // another host: stale only without a recent heartbeat
        let far = Holder {
            host: "elsewhere".into(),
            beat: unix_now() - STALE_AFTER_S - 5,
            ..live.clone()
        };
        std::fs::write(&path, serde_json::to_string(&far).unwrap()).unwrap();
        assert!(Lock::acquire(d.path(), "0-of-1").is_ok());
        let near = Holder {
            host: "elsewhere".into(),
            ..live
        };
        std::fs::write(&path, serde_json::to_string(&near).unwrap()).unwrap();
        assert!(Lock::acquire(d.path(), "0-of-1").is_err());
    }
}
