//! The FMU's log: the `fmi2CallbackLogger` the master hands to every
//! instance (a C shim, `logger.c`, formats the printf-style message and
//! calls [`fmu_master_log_message`]), the per-instance sink that keeps the
//! messages, and the quoting of what an FMU logged in an error.

use std::collections::VecDeque;
use std::ffi::c_void;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use fmi2_schema::{ModelDescription, VariableKind};
use fmi2_sys::{ComponentEnvironment, Fmi2String, RawStatus, Status};

use super::Fmu;
use super::binding::c_string;

/// The most messages kept per instance; older ones are dropped first.
const LOG_CAPACITY: usize = 10_000;
/// The most bytes of message text kept per instance (the quotes in errors
/// come from these); older messages are dropped first.
const LOG_KEPT_BYTES: usize = 1 << 20;
/// The longest message kept or shown, bytes; longer ones are cut.
const MAX_MESSAGE_BYTES: usize = 4096;
/// The most bytes `--log` writes to stderr in one process; past it the
/// messages are counted, not shown ([`stream_note`]).
pub const LOG_STREAM_BYTES: u64 = 16 << 20;

/// Bytes `--log` has written to stderr, and messages it left out.
static STREAMED_BYTES: AtomicU64 = AtomicU64::new(0);
static NOT_STREAMED: AtomicU64 = AtomicU64::new(0);

/// What `--log` left out past [`LOG_STREAM_BYTES`], if anything, as a
/// note for the end of a run.
pub fn stream_note() -> Option<String> {
    let n = NOT_STREAMED.load(Ordering::Relaxed);
    (n > 0).then(|| {
        format!(
            "{n} FMU log message{} not shown: --log writes at most {} MiB to stderr",
            if n == 1 { "" } else { "s" },
            LOG_STREAM_BYTES >> 20
        )
    })
}

/// Write one message to stderr as it comes (`--log`), within the
/// process's byte budget.
fn stream(message: &LogMessage) {
    use std::io::Write;
    let line = format!("log {}: {message}\n", message.instance);
    let before = STREAMED_BYTES.fetch_add(line.len() as u64, Ordering::Relaxed);
    if before + line.len() as u64 > LOG_STREAM_BYTES {
        NOT_STREAMED.fetch_add(1, Ordering::Relaxed);
        return;
    }
    // a closed stderr loses the message, nothing else
    let _ = std::io::stderr().lock().write_all(line.as_bytes());
}

/// `text` cut to at most [`MAX_MESSAGE_BYTES`] (at a character boundary).
fn cut(mut text: String) -> String {
    if text.len() > MAX_MESSAGE_BYTES {
        let mut end = MAX_MESSAGE_BYTES;
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        let cut_bytes = text.len() - end;
        text.truncate(end);
        text.push_str(&format!(" ... ({cut_bytes} more bytes)"));
    }
    text
}
/// The most log messages quoted in one error.
const MAX_QUOTED: usize = 8;

unsafe extern "C" {
    /// The C shim in `logger.c`, an `fmi2CallbackLogger`: formats the
    /// message with vsnprintf and hands it to [`fmu_master_log_message`].
    pub fn fmu_master_logger(
        env: ComponentEnvironment,
        instance: Fmi2String,
        status: RawStatus,
        category: Fmi2String,
        message: Fmi2String,
        ...
    );
}

/// One message an FMU passed to the logger callback.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    /// The instance name the FMU gave (normally the one we instantiated).
    pub instance: String,
    pub status: Status,
    pub category: String,
    /// The formatted text, with `#r12#`-style references replaced by the
    /// variable names.
    pub message: String,
}

impl std::fmt::Display for LogMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}]", self.status.name())?;
        if !self.category.is_empty() {
            write!(f, " [{}]", self.category)?;
        }
        write!(f, " {}", self.message)
    }
}

/// Where the logger callback puts an instance's messages. The instance's
/// `componentEnvironment` points here.
pub(super) struct LogSink {
    fmu: Arc<Fmu>,
    /// Write each message to stderr as it comes (`--log`).
    stream: bool,
    /// Bytes of the kept messages' text.
    kept_bytes: std::sync::atomic::AtomicUsize,
    /// Messages ever logged; lets a call find the ones logged during it
    /// without taking the lock.
    total: AtomicU64,
    messages: Mutex<VecDeque<LogMessage>>,
}

impl LogSink {
    pub(super) fn new(fmu: Arc<Fmu>, stream: bool) -> Arc<LogSink> {
        Arc::new(LogSink {
            fmu,
            stream,
            kept_bytes: std::sync::atomic::AtomicUsize::new(0),
            total: AtomicU64::new(0),
            messages: Mutex::new(VecDeque::new()),
        })
    }

    /// The `componentEnvironment` pointer for this sink.
    pub(super) fn environment(self: &Arc<Self>) -> ComponentEnvironment {
        Arc::as_ptr(self) as *mut c_void
    }

    fn push(&self, message: LogMessage) {
        if self.stream {
            stream(&message);
        }
        let size = |m: &LogMessage| m.message.len() + m.category.len() + m.instance.len();
        let mut q = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        let mut bytes = self.kept_bytes.load(Ordering::Relaxed) + size(&message);
        while !q.is_empty() && (q.len() >= LOG_CAPACITY || bytes > LOG_KEPT_BYTES) {
            if let Some(old) = q.pop_front() {
                bytes -= size(&old);
            }
        }
        self.kept_bytes.store(bytes, Ordering::Relaxed);
        q.push_back(message);
        self.total.fetch_add(1, Ordering::Release);
    }

    /// A mark for [`LogSink::since`]: the number of messages so far.
    pub(super) fn mark(&self) -> u64 {
        self.total.load(Ordering::Acquire)
    }

    /// The messages logged since `mark`, as far as they are still kept.
    fn since(&self, mark: u64) -> Vec<LogMessage> {
        let q = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        let new = self.total.load(Ordering::Acquire).saturating_sub(mark) as usize;
        let skip = q.len().saturating_sub(new);
        q.iter().skip(skip).cloned().collect()
    }

    /// Every kept message, oldest first; the sink is empty afterwards.
    pub(super) fn take(&self) -> Vec<LogMessage> {
        let mut q = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        self.kept_bytes.store(0, Ordering::Relaxed);
        q.drain(..).collect()
    }

    /// "; the FMU logged: ..." with the error messages logged since `mark`
    /// (or all messages, if none is an error), for an error message.
    pub(super) fn quote_since(&self, mark: u64) -> String {
        let new = self.since(mark);
        let errors: Vec<LogMessage> = new
            .iter()
            .filter(|m| m.status >= Status::Error)
            .cloned()
            .collect();
        let quoted = quote(if errors.is_empty() { &new } else { &errors });
        if quoted.is_empty() {
            " (the FMU logged no message)".into()
        } else {
            format!("; the FMU logged: {quoted}")
        }
    }
}

/// Called by the C shim `fmu_master_logger` (logger.c) with the formatted
/// text.
///
/// # Safety
/// `env` is NULL or the `componentEnvironment` of a live
/// [`FmuSlave`](super::FmuSlave) (an `Arc<LogSink>` pointer); the strings
/// are NULL or NUL-terminated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmu_master_log_message(
    env: ComponentEnvironment,
    instance: Fmi2String,
    status: RawStatus,
    category: Fmi2String,
    message: Fmi2String,
) {
    // SAFETY: the strings are NULL or NUL-terminated, valid for this call
    // (FMI 2.0 logger contract).
    let (instance, category, text) =
        unsafe { (c_string(instance), c_string(category), c_string(message)) };
    let status = Status::from_raw(status).unwrap_or(Status::Error);
    if env.is_null() {
        // A non-conforming FMU that dropped our componentEnvironment: do not
        // lose the message.
        eprintln!("{instance}: [{}] [{category}] {text}", status.name());
        return;
    }
    // SAFETY: env is the Arc<LogSink> pointer we passed in the callbacks;
    // the FmuSlave keeps that Arc alive until after fmi2FreeInstance, and
    // LogSink is Sync (the FMU may log from any thread).
    let sink = unsafe { &*(env as *const LogSink) };
    // Never unwind into C.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let message = cut(expand_references(&text, sink.fmu.model_description()));
        sink.push(LogMessage {
            instance,
            status,
            category,
            message,
        });
    }));
}

/// Replace FMI 2.0 variable references in a log message, `#r12#` (type
/// letter r/i/b/s and value reference), by the variable's name; `##` is a
/// literal `#`. Anything else is left as it is.
fn expand_references(text: &str, md: &ModelDescription) -> String {
    if !text.contains('#') {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find('#') {
        out.push_str(&rest[..start]);
        let after = &rest[start + 1..];
        if let Some(tail) = after.strip_prefix('#') {
            out.push('#');
            rest = tail;
            continue;
        }
        let name = after.find('#').and_then(|end| {
            let token = &after[..end];
            let kind = token.chars().next()?;
            let vr: u32 = token.get(1..)?.parse().ok()?;
            md.model_variables
                .variables
                .iter()
                .find(|v| {
                    v.value_reference == vr
                        && matches!(
                            (kind, &v.kind),
                            ('r', VariableKind::Real(_))
                                | ('i', VariableKind::Integer(_))
                                | ('i', VariableKind::Enumeration(_))
                                | ('b', VariableKind::Boolean(_))
                                | ('s', VariableKind::String(_))
                        )
                })
                .map(|v| (v.name.as_str(), end))
        });
        match name {
            Some((name, end)) => {
                out.push_str(name);
                rest = &after[end + 1..];
            }
            None => {
                out.push('#');
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// The messages as one line: "[fmi2Error] [cat] text | ...", at most the
/// last [`MAX_QUOTED`].
pub(super) fn quote(messages: &[LogMessage]) -> String {
    let skip = messages.len().saturating_sub(MAX_QUOTED);
    let mut parts: Vec<String> = messages[skip..].iter().map(|m| m.to_string()).collect();
    if skip > 0 {
        parts.insert(0, format!("({skip} earlier messages)"));
    }
    parts.join(" | ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn md() -> ModelDescription {
        ModelDescription::from_xml(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="3"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="3" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#,
        )
        .unwrap()
    }

    #[test]
    fn references_in_messages_become_names() {
        let md = md();
        assert_eq!(expand_references("#r3# < 0", &md), "x < 0");
        assert_eq!(
            expand_references("n=#i3#, ## #b3# #r9#", &md),
            "n=n, # #b3# #r9#"
        );
        assert_eq!(expand_references("100 # trailing", &md), "100 # trailing");
        assert_eq!(expand_references("no refs", &md), "no refs");
    }

    #[test]
    fn long_logs_are_quoted_from_the_end() {
        let m = |i: usize| LogMessage {
            instance: "a".into(),
            status: Status::Error,
            category: String::new(),
            message: format!("m{i}"),
        };
        let all: Vec<LogMessage> = (0..10).map(m).collect();
        let q = quote(&all);
        assert!(
            q.starts_with("(2 earlier messages) | [fmi2Error] m2"),
            "{q}"
        );
        assert!(q.ends_with("m9"), "{q}");
    }
}
