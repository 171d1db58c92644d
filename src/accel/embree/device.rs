//! The Embree device: creation from a config string, an error callback whose state the device
//! owns, and `check`, which turns the device's error state into a `Result` (Embree API
//! reference: `rtcNewDevice`, `rtcSetDeviceErrorFunction`, `rtcGetDeviceError`).
#![allow(unsafe_code)] // reason: this module wraps Embree's C API.

use std::collections::HashMap;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;
use std::thread::ThreadId;

use super::sys;
use crate::accel::AccelError;

/// What the error callback saw last, per thread; boxed so its address is stable for Embree's
/// user pointer. Embree keeps its error code per thread and device ("rtcGetDeviceError": "the
/// error code is stored per thread") and calls the error function on the thread whose API call
/// failed (errors in build tasks are re-raised on the thread that called `rtcCommitScene`), so
/// keying the message by thread means one thread's `check` never reports another's error.
#[derive(Default)]
struct ErrorState {
    last: Mutex<HashMap<ThreadId, String>>,
}

/// An Embree device. Dropping it releases Embree's reference (scenes hold their own).
pub struct Device {
    raw: sys::RTCDevice,
    errors: Box<ErrorState>,
}

// SAFETY: an `RTCDevice` is a reference-counted handle not tied to the thread that made it
// (Embree API reference, "rtcNewDevice": devices may be used and released from any thread);
// `ErrorState` is owned by the box and protected by its mutex.
unsafe impl Send for Device {}
// SAFETY: Embree's device functions are thread-safe ("Embree API": "all API calls are
// thread-safe unless stated otherwise"; the exceptions are per-object, like modifying one scene
// from two threads, which `&mut Scene` rules out), its error codes are per thread, and our
// error messages are kept per thread behind a mutex (see `ErrorState`).
unsafe impl Sync for Device {}

/// Embree's error callback: records the message; never unwinds into C.
extern "C" fn on_error(user: *mut c_void, code: sys::RTCError, message: *const c_char) {
    let _ = std::panic::catch_unwind(|| {
        let text = if message.is_null() {
            String::new()
        } else {
            // SAFETY: Embree passes a NUL-terminated string valid for the callback's duration.
            unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned()
        };
        // SAFETY: `user` is the `ErrorState` boxed in the `Device` that registered this
        // callback, which unregisters it before the box is freed.
        let state = unsafe { &*(user as *const ErrorState) };
        if let Ok(mut last) = state.last.lock() {
            last.insert(std::thread::current().id(), format!("{} ({text})", error_name(code)));
        }
    });
}

fn error_name(code: sys::RTCError) -> &'static str {
    match code {
        sys::RTC_ERROR_NONE => "no error",
        sys::RTC_ERROR_UNKNOWN => "unknown error",
        sys::RTC_ERROR_INVALID_ARGUMENT => "invalid argument",
        sys::RTC_ERROR_INVALID_OPERATION => "invalid operation",
        sys::RTC_ERROR_OUT_OF_MEMORY => "out of memory",
        sys::RTC_ERROR_UNSUPPORTED_CPU => "unsupported CPU",
        sys::RTC_ERROR_CANCELLED => "cancelled",
        _ => "unrecognised error",
    }
}

impl Device {
    /// A device with Embree's defaults.
    pub fn new() -> Result<Device, AccelError> {
        Device::with_config("")
    }

    /// A device from a config string such as `"threads=2,verbose=1"`.
    pub fn with_config(config: &str) -> Result<Device, AccelError> {
        let config =
            CString::new(config).map_err(|_| AccelError::Embree("config string contains NUL".into()))?;
        // SAFETY: `config` is a valid NUL-terminated string for the duration of the call.
        let raw = unsafe { sys::rtcNewDevice(config.as_ptr()) };
        if raw.is_null() {
            // SAFETY: rtcGetDeviceError accepts NULL and then reports the thread's last error.
            let code = unsafe { sys::rtcGetDeviceError(std::ptr::null_mut()) };
            return Err(AccelError::Embree(format!("rtcNewDevice failed: {}", error_name(code))));
        }
        let errors = Box::<ErrorState>::default();
        let user = &*errors as *const ErrorState as *mut c_void;
        // SAFETY: `raw` is a live device; `user` points to the boxed state that lives as long as
        // the device (the callback is removed in `Drop` before the box is freed).
        unsafe { sys::rtcSetDeviceErrorFunction(raw, Some(on_error), user) };
        Ok(Device { raw, errors })
    }

    /// The raw handle, for the other wrappers in this module.
    pub(super) fn raw(&self) -> sys::RTCDevice {
        self.raw
    }

    /// `Err` with the recorded message if Embree reported an error since the last check.
    pub fn check(&self, what: &str) -> Result<(), AccelError> {
        // SAFETY: `raw` is a live device.
        let code = unsafe { sys::rtcGetDeviceError(self.raw) };
        let recorded = self.errors.last.lock().ok().and_then(|mut l| l.remove(&std::thread::current().id()));
        if code == sys::RTC_ERROR_NONE && recorded.is_none() {
            return Ok(());
        }
        let message = recorded.unwrap_or_else(|| error_name(code).to_string());
        Err(AccelError::Embree(format!("{what}: {message}")))
    }

    /// Embree's version as "major.minor.patch", read from the library (not the headers).
    pub fn version(&self) -> String {
        let get = |p| {
            // SAFETY: `raw` is a live device and `p` a valid property.
            unsafe { sys::rtcGetDeviceProperty(self.raw, p) }
        };
        format!(
            "{}.{}.{}",
            get(sys::RTC_DEVICE_PROPERTY_VERSION_MAJOR),
            get(sys::RTC_DEVICE_PROPERTY_VERSION_MINOR),
            get(sys::RTC_DEVICE_PROPERTY_VERSION_PATCH)
        )
    }

    /// The widest native ray packet the library was built for, a proxy for its ISA.
    pub fn native_packet_width(&self) -> u32 {
        let has = |p| {
            // SAFETY: `raw` is a live device and `p` a valid property.
            unsafe { sys::rtcGetDeviceProperty(self.raw, p) != 0 }
        };
        if has(sys::RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) {
            16
        } else if has(sys::RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) {
            8
        } else if has(sys::RTC_DEVICE_PROPERTY_NATIVE_RAY4_SUPPORTED) {
            4
        } else {
            1
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: `raw` is live; removing the callback first means Embree can no longer touch
        // `errors` once the box is freed after this function.
        unsafe {
            sys::rtcSetDeviceErrorFunction(self.raw, None, std::ptr::null_mut());
            sys::rtcReleaseDevice(self.raw);
        }
    }
}

/// Sets flush-to-zero and denormals-are-zero in this thread's MXCSR, as Embree asks of every
/// thread that traces rays (Embree API reference, "Performance Recommendations"). Never
/// restored: call it only on threads the renderer owns (its rayon pool's start handler), so no
/// caller's thread has its float mode changed behind its back.
pub fn enable_flush_to_zero() {
    #[cfg(target_arch = "x86_64")]
    {
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr/ldmxcsr only read and write this thread's SSE control register, which
        // every x86_64 CPU has; `csr` is a valid, aligned u32 for both. Setting FTZ (bit 15) and
        // DAZ (bit 6) changes only how denormals round — no memory-safety property of Rust code
        // depends on denormals — and it is only called from the renderer's own pool threads
        // (`render::thread_pool`'s start handler), which run nothing but rendering.
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack));
            csr |= (1 << 15) | (1 << 6);
            std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly));
        }
    }
}
