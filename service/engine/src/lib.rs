//! Safe binding of the modeshaper engine's C ABI (`engine/include/modeshaper/c_api.h`).
//!
//! A job is JSON text in, result JSON text out; failures are results too
//! (`{"status": "error", "error": {"code", "message", "path"}}`), so `run_job` cannot fail.
//! Cancellation is a token that any thread may raise while the job runs on another.
use std::ffi::{c_char, c_double, c_void, CStr};
use std::ptr::NonNull;

mod ffi {
    use std::ffi::{c_char, c_double, c_int, c_void};

    #[repr(C)]
    pub struct MsCancelToken {
        _private: [u8; 0],
    }

    pub type ProgressFn = Option<unsafe extern "C" fn(*mut c_void, c_double, *const c_char)>;

    extern "C" {
        pub fn ms_cancel_token_new() -> *mut MsCancelToken;
        pub fn ms_cancel_token_cancel(token: *mut MsCancelToken);
        pub fn ms_cancel_token_is_cancelled(token: *const MsCancelToken) -> c_int;
        pub fn ms_cancel_token_free(token: *mut MsCancelToken);
        pub fn ms_run_job(
            job: *const c_char,
            length: usize,
            progress: ProgressFn,
            user: *mut c_void,
            cancel: *const MsCancelToken,
        ) -> *mut c_char;
        pub fn ms_validate_job(job: *const c_char, length: usize) -> *mut c_char;
        pub fn ms_job_kinds() -> *mut c_char;
        pub fn ms_version() -> *const c_char;
        pub fn ms_string_free(s: *mut c_char);
    }
}

/// A flag a running job polls; raise it from any thread with [`CancelToken::cancel`].
pub struct CancelToken(NonNull<ffi::MsCancelToken>);

// The token is an atomic int on the C++ side.
unsafe impl Send for CancelToken {}
unsafe impl Sync for CancelToken {}

impl CancelToken {
    pub fn new() -> Self {
        let raw = unsafe { ffi::ms_cancel_token_new() };
        CancelToken(NonNull::new(raw).expect("ms_cancel_token_new: out of memory"))
    }
    pub fn cancel(&self) {
        unsafe { ffi::ms_cancel_token_cancel(self.0.as_ptr()) }
    }
    pub fn is_cancelled(&self) -> bool {
        unsafe { ffi::ms_cancel_token_is_cancelled(self.0.as_ptr()) != 0 }
    }
}

impl Default for CancelToken {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for CancelToken {
    fn drop(&mut self) {
        unsafe { ffi::ms_cancel_token_free(self.0.as_ptr()) }
    }
}

/// Takes ownership of an engine-allocated string.
fn take(raw: *mut c_char) -> String {
    if raw.is_null() {
        return r#"{"status":"error","error":{"code":"internal","message":"engine returned no result","path":""}}"#
            .to_string();
    }
    let s = unsafe { CStr::from_ptr(raw) }.to_string_lossy().into_owned();
    unsafe { ffi::ms_string_free(raw) };
    s
}

unsafe extern "C" fn progress_trampoline(user: *mut c_void, fraction: c_double, stage: *const c_char) {
    let callback = &mut *(user as *mut &mut dyn FnMut(f64, &str));
    let stage = if stage.is_null() { "" } else { CStr::from_ptr(stage).to_str().unwrap_or("") };
    // A panic must not unwind into C++.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| callback(fraction, stage)));
}

/// Runs a job to completion on the calling thread and returns the result JSON.
pub fn run_job(job_json: &str, progress: Option<&mut dyn FnMut(f64, &str)>, cancel: Option<&CancelToken>) -> String {
    let cancel_ptr = cancel.map_or(std::ptr::null(), |c| c.0.as_ptr() as *const _);
    match progress {
        Some(mut cb) => {
            let mut cb_ref: &mut dyn FnMut(f64, &str) = &mut cb;
            let user = &mut cb_ref as *mut &mut dyn FnMut(f64, &str) as *mut c_void;
            take(unsafe {
                ffi::ms_run_job(job_json.as_ptr() as *const c_char, job_json.len(), Some(progress_trampoline), user, cancel_ptr)
            })
        }
        None => take(unsafe {
            ffi::ms_run_job(job_json.as_ptr() as *const c_char, job_json.len(), None, std::ptr::null_mut(), cancel_ptr)
        }),
    }
}

/// Parses and validates a job without running its numerics.
pub fn validate_job(job_json: &str) -> String {
    take(unsafe { ffi::ms_validate_job(job_json.as_ptr() as *const c_char, job_json.len()) })
}

/// The job kinds the engine serves, as a JSON array of `{"name", "summary"}`.
pub fn job_kinds() -> String {
    take(unsafe { ffi::ms_job_kinds() })
}

/// The engine version string.
pub fn version() -> &'static str {
    unsafe { CStr::from_ptr(ffi::ms_version()) }.to_str().unwrap_or("unknown")
}
