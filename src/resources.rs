//! What the machine gives a run: memory available (the cgroup limit where there is one,
//! else `MemAvailable`) and worker threads. A run or study that would not fit is refused
//! before anything is allocated or written.

use crate::error::{Error, Result};

/// Samples with more bonds than this write only their broken bonds to `bonds.csv`
/// unless every bond is asked for (`--bonds all`): such tables run to hundreds of MB.
pub const BONDS_CSV_ALL_UP_TO: usize = 1_000_000;

/// Longest side of the sample in a picture, px: large samples stay readable pictures,
/// not gigapixel files.
pub const MAX_SAMPLE_PIXELS: f64 = 4096.0;

/// Environment variable that caps the memory brittle plans with, in bytes or with a
/// `K`, `M`, `G` or `T` suffix (powers of 1024), e.g. `BRITTLE_MEMORY_LIMIT=8G`: a cap
/// for the whole process, so what it already holds counts against it. Useful where the
/// scheduler's limit is not visible as a cgroup.
pub const MEMORY_LIMIT_VAR: &str = "BRITTLE_MEMORY_LIMIT";

/// Memory this process may still use, bytes, and where the figure comes from; `None`
/// when the platform says nothing (then no memory check is made). A
/// [`MEMORY_LIMIT_VAR`] that is not a size is an error on it, not a cap left off.
pub fn available_memory() -> Result<Option<(u64, String)>> {
    let mut best: Option<(u64, String)> = None;
    let mut take = |v: u64, what: String| {
        if best.as_ref().is_none_or(|(b, _)| v < *b) {
            best = Some((v, what));
        }
    };
    if let Some(v) = mem_available() {
        take(v, "MemAvailable in /proc/meminfo".into());
    }
    if let Some((v, what)) = cgroup_room() {
        take(v, what);
    }
    if let Ok(s) = std::env::var(MEMORY_LIMIT_VAR) {
        let v = parse_size(&s).ok_or_else(|| {
            Error::config(
                MEMORY_LIMIT_VAR,
                format!(
                    "`{s}` is not a size: give bytes, or a number of 0 or more with K, M, G or T (powers of 1024; a B or iB after it is allowed), e.g. 8G or 512MiB"
                ),
            )
        })?;
        // A budget for the whole process: what it holds already is spent.
        let held = resident_bytes().unwrap_or(0);
        take(
            v.saturating_sub(held),
            format!("{MEMORY_LIMIT_VAR}={s} less this process's resident memory"),
        );
    }
    Ok(best)
}

/// Resident memory of this process, bytes (`VmRSS` in `/proc/self/status`).
fn resident_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Parses `123`, `64K`, `1.5G`, `512MiB`, `8GB` (powers of 1024) into bytes.
pub fn parse_size(s: &str) -> Option<u64> {
    let s = s.trim();
    let upper = s.to_ascii_uppercase();
    let s = match (upper.strip_suffix("IB"), upper.strip_suffix('B')) {
        (Some(head), _) | (None, Some(head)) if head.ends_with(['K', 'M', 'G', 'T']) => {
            &s[..head.len()]
        }
        _ => s,
    };
    let (digits, mult) = match s.chars().last()?.to_ascii_uppercase() {
        'K' => (&s[..s.len() - 1], 1u64 << 10),
        'M' => (&s[..s.len() - 1], 1 << 20),
        'G' => (&s[..s.len() - 1], 1 << 30),
        'T' => (&s[..s.len() - 1], 1 << 40),
        _ => (s, 1),
    };
    let v: f64 = digits.trim().parse().ok()?;
    (v.is_finite() && v >= 0.0).then_some((v * mult as f64) as u64)
}

fn mem_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Limit minus usage of this process's memory cgroup (v2, else v1).
fn cgroup_room() -> Option<(u64, String)> {
    let read = |p: &str| std::fs::read_to_string(p).ok();
    let num = |s: Option<String>| s.and_then(|t| t.trim().parse::<u64>().ok());
    // cgroup v2: "0::/path" in /proc/self/cgroup.
    if let Some(text) = read("/proc/self/cgroup") {
        for line in text.lines() {
            if let Some(path) = line.strip_prefix("0::") {
                for dir in [format!("/sys/fs/cgroup{path}"), "/sys/fs/cgroup".into()] {
                    if let Some(max) = num(read(&format!("{dir}/memory.max"))) {
                        let used = num(read(&format!("{dir}/memory.current"))).unwrap_or(0);
                        return Some((
                            max.saturating_sub(used),
                            format!("the cgroup limit {dir}/memory.max less its usage"),
                        ));
                    }
                }
            }
        }
    }
    let v1 = "/sys/fs/cgroup/memory";
    let max = num(read(&format!("{v1}/memory.limit_in_bytes")))?;
    if max >= 1 << 60 {
        return None; // "unlimited"
    }
    let used = num(read(&format!("{v1}/memory.usage_in_bytes"))).unwrap_or(0);
    Some((
        max.saturating_sub(used),
        format!("the cgroup limit {v1}/memory.limit_in_bytes less its usage"),
    ))
}

/// `bytes` in GiB or MiB for messages.
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", b / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    }
}

/// Refuses (a config error on `key`) a plan that needs more than the available memory.
/// `what` says what needs it, `hint` how to need less.
pub fn check_memory(needed: u64, key: &str, what: &str, hint: &str) -> Result<()> {
    let Some((avail, source)) = available_memory()? else {
        return Ok(());
    };
    if needed > avail {
        return Err(Error::config(
            key,
            format!(
                "{what} needs about {} of memory, but {} is available ({source}); {hint}",
                human(needed),
                human(avail)
            ),
        ));
    }
    Ok(())
}

/// Cores this process may run on.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Worker threads for `requested` (0 = every core). More than the cores is clamped to
/// them (the runs are compute-bound, so more threads only add memory), with a notice.
pub fn worker_threads(requested: usize) -> (usize, Option<String>) {
    let n = cores();
    match requested {
        0 => (n, None),
        r if r > n => (
            n,
            Some(format!(
                "note: --threads {r} is more than the {n} cores this process may use; using {n}"
            )),
        ),
        r => (r, None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_suffixes() {
        assert_eq!(parse_size("1024"), Some(1024));
        assert_eq!(parse_size("8G"), Some(8 << 30));
        assert_eq!(parse_size("1.5k"), Some(1536));
        assert_eq!(parse_size("lots"), None);
        assert_eq!(parse_size("-1G"), None);
        assert_eq!(parse_size("100MB"), Some(100 << 20));
        assert_eq!(parse_size("512MiB"), Some(512 << 20));
        assert_eq!(parse_size("8gib"), Some(8 << 30));
        assert_eq!(parse_size("8X"), None);
        assert_eq!(parse_size("B"), None);
        assert_eq!(parse_size("100B"), None);
    }

    #[test]
    fn threads_are_clamped_to_the_cores() {
        let n = cores();
        assert_eq!(worker_threads(0), (n, None));
        assert_eq!(worker_threads(1).0, 1);
        let (t, note) = worker_threads(100_000);
        assert_eq!(t, n);
        assert!(note.unwrap().contains("100000"));
    }
}
