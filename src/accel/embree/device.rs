//! The Embree device: creation from a config string, an error callback whose state the device
//! owns, and `check`, which turns the device's error state into a `Result` (Embree API
//! reference: `rtcNewDevice`, `rtcSetDeviceErrorFunction`, `rtcGetDeviceError`).
#![allow(unsafe_code)] // reason: this module wraps Embree's C API.

use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

use super::sys;
use crate::accel::AccelError;

/// What the error callback saw last; boxed so its address is stable for Embree's user pointer.
#[derive(Default)]
struct ErrorState {
    last: Mutex<Option<String>>,
}

/// An Embree device. Dropping it releases Embree's reference (scenes hold their own).
pub struct Device {
    raw: sys::RTCDevice,
    errors: Box<ErrorState>,
}

// SAFETY: Embree devices are thread-safe (the API reference allows calling any device function
// from any thread); `ErrorState` is protected by its mutex.
unsafe impl Send for Device {}
// SAFETY: as above.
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
            *last = Some(format!("{} ({text})", error_name(code)));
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
        let recorded = self.errors.last.lock().ok().and_then(|mut l| l.take());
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
/// thread that traces rays (Embree API reference, "Performance Recommendations").
pub fn enable_flush_to_zero() {
    #[cfg(target_arch = "x86_64")]
    {
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr/ldmxcsr only read and write this thread's SSE control register;
        // setting FTZ (bit 15) and DAZ (bit 6) changes denormal handling, nothing else.
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack));
            csr |= (1 << 15) | (1 << 6);
            std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly));
        }
    }
}
