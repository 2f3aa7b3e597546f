//! Machine resources: refuse requests that cannot fit before allocating for them.

/// Bytes of memory available to this process now (Linux `MemAvailable`), if known.
pub fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Formats a byte count as GiB/MiB for messages.
pub fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", b / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    }
}

/// A request refused before any work: the option, its value and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{option} {value}: {message}")]
#[non_exhaustive]
pub struct RequestError {
    /// The option, by field name.
    pub option: &'static str,
    /// Its value.
    pub value: String,
    /// Why it is refused.
    pub message: String,
}

impl RequestError {
    /// A refusal of `option` at `value`.
    pub fn new(option: &'static str, value: impl std::fmt::Display, message: &str) -> Self {
        RequestError {
            option,
            value: value.to_string(),
            message: message.into(),
        }
    }
}

/// Refuses `option value` when its estimated `bytes` exceed the available memory.
pub fn check_request(
    option: &'static str,
    value: impl std::fmt::Display,
    bytes: u64,
) -> Result<(), RequestError> {
    match available_memory() {
        Some(avail) if bytes > avail => Err(RequestError {
            option,
            value: value.to_string(),
            message: format!(
                "needs about {} of memory, but only {} is available",
                human_bytes(bytes),
                human_bytes(avail)
            ),
        }),
        _ => Ok(()),
    }
}
