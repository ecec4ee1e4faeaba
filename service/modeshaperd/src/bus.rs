//! The server's DDS endpoints: a safe wrapper over the C++ Fast DDS shim
//! (`service/bus/include/modeshaper/bus/server_bus.h`).
//!
//! Requests and cancels arrive on Fast DDS listener threads and are handed, copied, to the
//! server's `Sink` on those threads; statuses, results and server info are published from any
//! thread.
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::ptr::NonNull;

use crate::job::JobId;

mod ffi {
    use std::ffi::{c_char, c_int, c_void};

    #[repr(C)]
    #[derive(Clone, Copy)]
    pub struct SampleIdentity {
        pub bytes: [u8; 24],
        pub valid: c_int,
    }

    #[repr(C)]
    pub struct Request {
        pub job_id: *const u8,
        pub client_id: *const c_char,
        pub target: *const c_char,
        pub kind: *const c_char,
        pub job_json: *const c_char,
        pub job_json_len: usize,
        pub deadline_s: f64,
        pub identity: SampleIdentity,
    }

    pub type RequestFn = Option<unsafe extern "C" fn(*mut c_void, *const Request)>;
    pub type ControlFn = Option<unsafe extern "C" fn(*mut c_void, *const u8, c_int, *const c_char)>;

    #[repr(C)]
    pub struct ServerConfig {
        pub domain: c_int,
        pub server_id: *const c_char,
        pub profiles_path: *const c_char,
        pub user: *mut c_void,
        pub on_request: RequestFn,
        pub on_control: ControlFn,
    }

    #[repr(C)]
    pub struct Status {
        pub job_id: *const u8,
        pub client_id: *const c_char,
        pub state: c_int,
        pub progress: f64,
        pub stage: *const c_char,
        pub message: *const c_char,
    }

    #[repr(C)]
    pub struct JobResult {
        pub job_id: *const u8,
        pub client_id: *const c_char,
        pub outcome: c_int,
        pub error_code: *const c_char,
        pub error_message: *const c_char,
        pub error_path: *const c_char,
        pub result_json: *const c_char,
        pub result_json_len: usize,
        pub wall_time_s: f64,
        pub from_store: c_int,
        pub related: *const SampleIdentity,
    }

    #[repr(C)]
    pub struct ServerInfo {
        pub version: *const c_char,
        pub engine_version: *const c_char,
        pub kinds: *const c_char,
        pub workers: u32,
        pub queue_capacity: u32,
        pub queued: u32,
        pub running: u32,
        pub completed: u64,
        pub max_request_bytes: u64,
    }

    #[repr(C)]
    pub struct Server {
        _private: [u8; 0],
    }

    extern "C" {
        pub fn msb_server_new(config: *const ServerConfig, error: *mut c_char, error_len: usize) -> *mut Server;
        pub fn msb_server_publish_status(server: *mut Server, status: *const Status) -> c_int;
        pub fn msb_server_publish_result(server: *mut Server, result: *const JobResult) -> c_int;
        pub fn msb_server_publish_info(server: *mut Server, info: *const ServerInfo) -> c_int;
        pub fn msb_server_rotate_state_writers(server: *mut Server) -> i64;
        pub fn msb_server_release_job(server: *mut Server, generation: u64, job_id: *const u8) -> c_int;
        pub fn msb_server_retire_state_writers(server: *mut Server, generation: u64) -> c_int;
        pub fn msb_server_stop(server: *mut Server);
        pub fn msb_server_free(server: *mut Server);
    }
}

/// The RTPS identity of the request sample, handed back as the reply's related_sample_identity.
#[derive(Clone, Copy)]
pub struct SampleIdentity(ffi::SampleIdentity);

impl SampleIdentity {
    pub const NONE: SampleIdentity = SampleIdentity(ffi::SampleIdentity { bytes: [0; 24], valid: 0 });
}

/// A job request as it came off the bus, before any checking.
pub struct Request {
    pub job_id: JobId,
    pub client_id: String,
    pub target: String,
    pub kind: String,
    pub job_json: Vec<u8>,
    pub deadline_s: f64,
    pub identity: SampleIdentity,
}

pub enum Inbound {
    Request(Request),
    Cancel { job_id: JobId, client_id: String },
}

/// Job states and outcomes as the IDL numbers them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Queued = 1,
    Running = 2,
    Succeeded = 3,
    Failed = 4,
    Cancelled = 5,
    TimedOut = 6,
    Rejected = 7,
}

impl State {
    pub fn name(self) -> &'static str {
        match self {
            State::Queued => "queued",
            State::Running => "running",
            State::Succeeded => "succeeded",
            State::Failed => "failed",
            State::Cancelled => "cancelled",
            State::TimedOut => "timed_out",
            State::Rejected => "rejected",
        }
    }
    pub fn from_name(name: &str) -> Option<State> {
        [State::Queued, State::Running, State::Succeeded, State::Failed, State::Cancelled, State::TimedOut, State::Rejected]
            .into_iter()
            .find(|s| s.name() == name)
    }
    pub fn is_final(self) -> bool {
        !matches!(self, State::Queued | State::Running)
    }
}

/// A reply to a job: the engine's result document, or a typed error.
#[derive(Clone, Debug, PartialEq)]
pub struct Reply {
    pub state: State,
    pub error_code: String,
    pub error_message: String,
    pub error_path: String,
    pub result_json: String,
    pub wall_time_s: f64,
}

impl Reply {
    pub fn rejected(code: &str, path: &str, message: String) -> Reply {
        Reply {
            state: State::Rejected,
            error_code: code.to_string(),
            error_message: message,
            error_path: path.to_string(),
            result_json: String::new(),
            wall_time_s: 0.0,
        }
    }
    pub fn ok(&self) -> bool {
        self.state == State::Succeeded
    }
}

pub struct ServerInfo<'a> {
    pub version: &'a str,
    pub engine_version: &'a str,
    pub kinds: &'a str,
    pub workers: u32,
    pub queue_capacity: u32,
    pub queued: u32,
    pub running: u32,
    pub completed: u64,
    pub max_request_bytes: u64,
}

/// Where the listener threads deliver requests and cancels. It runs on a Fast DDS reception
/// thread: it must be quick and must not call into the bus itself (hand publishing to
/// another thread), or a writer rotation or `stop` could wait on it.
pub type Sink = Box<dyn Fn(Inbound) + Send + Sync>;

pub struct Bus {
    raw: NonNull<ffi::Server>,
    sink: *mut Sink,
}

// The shim's publish functions are thread-safe; the sink is only read by listener threads.
unsafe impl Send for Bus {}
unsafe impl Sync for Bus {}

fn cstring(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).expect("NUL bytes were replaced")
}

unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// A panic must not unwind into Fast DDS (it would abort the process): it is logged and the
/// event dropped.
fn deliver(sink: &Sink, event: Inbound) {
    if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| sink(event))).is_err() {
        tracing::error!("a request or cancel panicked in its handler; dropped");
    }
}

unsafe extern "C" fn on_request(user: *mut c_void, r: *const ffi::Request) {
    let sink = &*(user as *const Sink);
    let r = &*r;
    let mut id = [0u8; 16];
    id.copy_from_slice(std::slice::from_raw_parts(r.job_id, 16));
    let job_json = if r.job_json.is_null() {
        Vec::new()
    } else {
        std::slice::from_raw_parts(r.job_json as *const u8, r.job_json_len).to_vec()
    };
    deliver(sink, Inbound::Request(Request {
        job_id: JobId(id),
        client_id: text(r.client_id),
        target: text(r.target),
        kind: text(r.kind),
        job_json,
        deadline_s: r.deadline_s,
        identity: SampleIdentity(r.identity),
    }));
}

unsafe extern "C" fn on_control(user: *mut c_void, job_id: *const u8, action: c_int, client_id: *const c_char) {
    const CANCEL: c_int = 1;
    if action != CANCEL {
        return;
    }
    let sink = &*(user as *const Sink);
    let mut id = [0u8; 16];
    id.copy_from_slice(std::slice::from_raw_parts(job_id, 16));
    deliver(sink, Inbound::Cancel { job_id: JobId(id), client_id: text(client_id) });
}

impl Bus {
    /// Joins the domain as `server_id`; requests and cancels go to `sink`, on the listener
    /// threads.
    pub fn open(domain: i32, server_id: &str, profiles: Option<&str>, sink: Sink) -> Result<Bus, String> {
        let id = cstring(server_id);
        let profiles = profiles.map(cstring);
        let sink = Box::into_raw(Box::new(sink));
        let config = ffi::ServerConfig {
            domain,
            server_id: id.as_ptr(),
            profiles_path: profiles.as_ref().map_or(std::ptr::null(), |p| p.as_ptr()),
            user: sink as *mut c_void,
            on_request: Some(on_request),
            on_control: Some(on_control),
        };
        let mut error = vec![0 as c_char; 512];
        let raw = unsafe { ffi::msb_server_new(&config, error.as_mut_ptr(), error.len()) };
        match NonNull::new(raw) {
            Some(raw) => Ok(Bus { raw, sink }),
            None => {
                drop(unsafe { Box::from_raw(sink) });
                Err(unsafe { text(error.as_ptr()) })
            }
        }
    }

    pub fn publish_status(&self, id: &JobId, client_id: &str, state: State, progress: f64, stage: &str, message: &str) -> bool {
        let (client, stage, message) = (cstring(client_id), cstring(stage), cstring(message));
        let s = ffi::Status {
            job_id: id.0.as_ptr(),
            client_id: client.as_ptr(),
            state: state as c_int,
            progress,
            stage: stage.as_ptr(),
            message: message.as_ptr(),
        };
        unsafe { ffi::msb_server_publish_status(self.raw.as_ptr(), &s) == 0 }
    }

    pub fn publish_result(&self, id: &JobId, client_id: &str, reply: &Reply, from_store: bool, related: SampleIdentity) -> bool {
        let client = cstring(client_id);
        let (code, message, path) = (cstring(&reply.error_code), cstring(&reply.error_message), cstring(&reply.error_path));
        const OK: c_int = 1;
        const ERROR: c_int = 2;
        let r = ffi::JobResult {
            job_id: id.0.as_ptr(),
            client_id: client.as_ptr(),
            outcome: if reply.ok() { OK } else { ERROR },
            error_code: code.as_ptr(),
            error_message: message.as_ptr(),
            error_path: path.as_ptr(),
            result_json: reply.result_json.as_ptr() as *const c_char,
            result_json_len: reply.result_json.len(),
            wall_time_s: reply.wall_time_s,
            from_store: from_store as c_int,
            related: &related.0,
        };
        unsafe { ffi::msb_server_publish_result(self.raw.as_ptr(), &r) == 0 }
    }

    /// Starts the next generation of status and result writers (see server_bus.h and
    /// `retention`); the new current generation's number, or None when the writers could not
    /// be created (the current ones stay).
    pub fn rotate_state_writers(&self) -> Option<u64> {
        let g = unsafe { ffi::msb_server_rotate_state_writers(self.raw.as_ptr()) };
        (g >= 0).then_some(g as u64)
    }

    /// Unregisters the job's status and result instances in the writers of `generation`:
    /// a mask (1 status, 2 result), -2 for an unknown generation, -1 once stopped.
    pub fn release_job(&self, generation: u64, id: &JobId) -> i32 {
        unsafe { ffi::msb_server_release_job(self.raw.as_ptr(), generation, id.0.as_ptr()) }
    }

    /// Deletes the retired writer generations numbered <= `generation`.
    pub fn retire_state_writers(&self, generation: u64) -> i32 {
        unsafe { ffi::msb_server_retire_state_writers(self.raw.as_ptr(), generation) }
    }

    pub fn publish_info(&self, info: &ServerInfo) -> bool {
        let (v, e, k) = (cstring(info.version), cstring(info.engine_version), cstring(info.kinds));
        let raw = ffi::ServerInfo {
            version: v.as_ptr(),
            engine_version: e.as_ptr(),
            kinds: k.as_ptr(),
            workers: info.workers,
            queue_capacity: info.queue_capacity,
            queued: info.queued,
            running: info.running,
            completed: info.completed,
            max_request_bytes: info.max_request_bytes,
        };
        unsafe { ffi::msb_server_publish_info(self.raw.as_ptr(), &raw) == 0 }
    }
}

impl Bus {
    /// Detaches the listeners and deletes the DDS entities; later publishes fail (return false).
    /// Waits for publishes in progress. Safe to call from any thread, more than once.
    pub fn stop(&self) {
        unsafe { ffi::msb_server_stop(self.raw.as_ptr()) }
    }
}

impl Drop for Bus {
    fn drop(&mut self) {
        unsafe {
            ffi::msb_server_free(self.raw.as_ptr());
            drop(Box::from_raw(self.sink));
        }
    }
}
